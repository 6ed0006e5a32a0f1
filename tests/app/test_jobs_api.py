"""The jobs API on the real store (an SQLite file) and real worker processes: submit, stream,
resume with Last-Event-ID, several listeners, cancel, delete, failures, every job kind."""

from __future__ import annotations

import json
import threading
import time
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from app.jobs.results import render
from app.jobs.service import finite_json
from bogie import presets
from bogie.studies.sweep import SweepOptions, record_to_dict, sweep
from tests.app.conftest import read_events, submit, wait_for

# The stand-in bogie of docs/model.md section 7 (the default preset is the paper's, gao2012).
REFERENCE = {"preset": "reference"}
SWEEP = {
    "kind": "sweep",
    "params": REFERENCE,
    "v_start": 90.0,
    "v_end": 92.0,
    "dv": 0.5,
    "direction": "both",
    "transient": 1.0,
    "record": 1.0,
}
LONG_SWEEP = {
    "kind": "sweep",
    "params": REFERENCE,
    "v_start": 80.0,
    "v_end": 120.0,
    "dv": 0.1,
    "transient": 3.0,
    "record": 5.0,
}


def test_sweep_streams_every_speed_as_the_core_computes_it(client: TestClient) -> None:
    job = submit(client, SWEEP)
    assert job["status"] == "queued" and job["progress"] == {
        "done": 0,
        "total": 10,
        "fraction": 0.0,
    }
    events = read_events(client, job["id"])
    records, end = events[:-1], events[-1]
    assert [int(e["id"]) for e in records] == list(range(1, 11))
    assert end == {"event": "end", "data": {"status": "succeeded", "records": 10, "error": None}}
    # The same speeds computed by the core in this process: identical, bit for bit (one chunk
    # per direction on two workers is the sequential sweep).
    expected = [
        finite_json(record_to_dict(r, ("yt", "yw1")))
        for r in sweep(
            presets.get("reference"),
            SweepOptions(
                v_start=90.0, v_end=92.0, dv=0.5, direction="both", transient=1.0, record=1.0
            ),
        )
    ]
    key = lambda r: (r["direction"], r["index"])  # noqa: E731
    assert sorted((e["data"] for e in records), key=key) == sorted(expected, key=key)

    final = client.get(f"/api/v1/jobs/{job['id']}").json()
    assert final["status"] == "succeeded" and final["progress"]["fraction"] == 1.0
    assert final["started"] >= final["created"] and final["elapsed"] > 0
    result = client.get(f"/api/v1/jobs/{job['id']}/result").json()
    assert result["format"] == "bogie.sweep" and result["job"]["complete"] is True
    assert len(result["records"]) == 10 and "transitions" in result
    csv = client.get(f"/api/v1/jobs/{job['id']}/result", params={"format": "csv"})
    assert csv.headers["content-type"].startswith("text/csv")
    rows = csv.text.strip().splitlines()
    points = sum(len(r["sigma1"]["yt"]) + len(r["sigma2"]["yt"]) for r in expected)
    assert rows[0] == "direction,speed,section,yt,yw1,classification,refined"
    assert len(rows) == points + 1


def test_last_event_id_gives_exactly_the_records_after_it(client: TestClient) -> None:
    job = submit(client, LONG_SWEEP | {"v_end": 84.0})  # 41 speeds
    first = read_events(client, job["id"], stop_after=5)  # while it runs
    assert [int(e["id"]) for e in first] == [1, 2, 3, 4, 5]
    rest = read_events(client, job["id"], last_event_id=5)
    assert [int(e["id"]) for e in rest[:-1]] == list(range(6, 42))
    assert rest[-1]["data"]["status"] == "succeeded"
    # Long finished: the same records from the store.
    again = read_events(client, job["id"], last_event_id=3)
    assert [e["data"] for e in again[:-1]] == [e["data"] for e in first[3:] + rest[:-1]]
    assert read_events(client, job["id"], last_event_id=41) == [rest[-1]]
    speeds = [e["data"]["speed"] for e in first + rest[:-1]]
    assert np.allclose(speeds, np.arange(80.0, 84.05, 0.1))


def test_two_clients_see_the_same_records(client: TestClient) -> None:
    job = submit(client, LONG_SWEEP | {"v_end": 83.0})
    seen: dict[int, list[Any]] = {}

    def listen(number: int) -> None:
        seen[number] = read_events(client, job["id"])

    threads = [threading.Thread(target=listen, args=(k,)) for k in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(120)
    assert len(seen[0]) == 32 and seen[0] == seen[1]


def test_delete_cancels_a_running_job_within_a_second_then_deletes_it(client: TestClient) -> None:
    job = submit(client, LONG_SWEEP)
    read_events(client, job["id"], stop_after=2)
    cancelled = client.delete(f"/api/v1/jobs/{job['id']}")
    assert cancelled.status_code == 200 and cancelled.json()["status"] == "cancelled"
    time.sleep(1.0)
    count = client.get(f"/api/v1/jobs/{job['id']}").json()["records"]
    time.sleep(1.0)
    stopped = client.get(f"/api/v1/jobs/{job['id']}").json()
    assert stopped["records"] == count < 401 and stopped["status"] == "cancelled"
    end = read_events(client, job["id"])[-1]
    assert end["event"] == "end" and end["data"]["status"] == "cancelled"
    # The workers are free: a new job runs at once.
    quick = submit(client, SWEEP | {"direction": "up", "v_end": 90.0})
    wait_for(client, quick["id"], "succeeded", timeout=30)
    assert client.delete(f"/api/v1/jobs/{job['id']}", params=CANCELLED).status_code == 204
    assert client.get(f"/api/v1/jobs/{job['id']}").status_code == 404
    assert client.get(f"/api/v1/jobs/{job['id']}/events").status_code == 404
    assert client.get(f"/api/v1/jobs/{job['id']}/result").status_code == 404
    assert client.delete(f"/api/v1/jobs/{job['id']}", params=CANCELLED).status_code == 404


CANCELLED = {"status": "cancelled"}


def test_a_delete_naming_the_status_it_saw_does_nothing_once_the_job_changed(
    client: TestClient,
) -> None:
    """A DELETE meant to cancel a running job that comes after the job finished (it waited
    behind other requests) must not delete the job's records: with ``status`` it is done only
    in that status, 409 otherwise; without one it never deletes records."""
    running = submit(client, LONG_SWEEP)
    read_events(client, running["id"], stop_after=1)
    refused = client.delete(f"/api/v1/jobs/{running['id']}", params={"status": "queued"})
    assert refused.status_code == 409 and "running, not queued" in refused.json()["detail"]
    cancelled = client.delete(f"/api/v1/jobs/{running['id']}", params={"status": "running"})
    assert cancelled.status_code == 200 and cancelled.json()["status"] == "cancelled"
    done = submit(client, SWEEP | {"direction": "up", "v_end": 90.0})
    finished = wait_for(client, done["id"], "succeeded")
    late = client.delete(f"/api/v1/jobs/{done['id']}", params={"status": "running"})
    assert late.status_code == 409 and "succeeded, not running" in late.json()["detail"]
    kept = client.get(f"/api/v1/jobs/{done['id']}/result").json()
    assert kept["job"]["status"] == "succeeded" and len(kept["records"]) == finished["records"]
    # Without a status, a DELETE only cancels: a finished job's records stay.
    plain = client.delete(f"/api/v1/jobs/{done['id']}")
    assert plain.status_code == 409 and "?status=succeeded" in plain.json()["detail"]
    assert client.get(f"/api/v1/jobs/{done['id']}").json()["status"] == "succeeded"
    named = client.delete(f"/api/v1/jobs/{done['id']}", params={"status": "succeeded"})
    assert named.status_code == 204
    assert client.get(f"/api/v1/jobs/{done['id']}").status_code == 404


def test_a_submission_runs_no_study_code_while_the_workers_are_busy(client: TestClient) -> None:
    """A calibration's first evaluation is its job's first record, made on a worker as the
    job runs: a submission while the workers are busy is stored and answered at once (no
    records yet), and the service goes on answering."""
    busy = submit(client, LONG_SWEEP)
    read_events(client, busy["id"], stop_after=1)
    waiting = [submit(client, CALIBRATION) for _ in range(3)]
    assert [(job["status"], job["records"]) for job in waiting] == [("queued", 0)] * 3
    assert client.get("/api/v1/health").status_code == 200
    for job in [busy, *waiting]:
        assert client.delete(f"/api/v1/jobs/{job['id']}").json()["status"] == "cancelled"


def test_cancel_stops_an_unfinished_job_and_never_deletes(client: TestClient) -> None:
    """POST /cancel: no race with the job's end (a DELETE of a job that has just finished
    deletes it): a finished job is kept and the answer is 409."""
    job = submit(client, LONG_SWEEP)
    read_events(client, job["id"], stop_after=2)
    cancelled = client.post(f"/api/v1/jobs/{job['id']}/cancel")
    assert cancelled.status_code == 200 and cancelled.json()["status"] == "cancelled"
    again = client.post(f"/api/v1/jobs/{job['id']}/cancel")
    assert again.status_code == 409 and "cancelled job cannot cancel" in again.json()["detail"]
    assert client.get(f"/api/v1/jobs/{job['id']}").json()["status"] == "cancelled"
    assert client.post(f"/api/v1/jobs/{'0' * 32}/cancel").status_code == 404


def test_a_failing_job_fails_with_its_reason_and_disturbs_no_other(client: TestClient) -> None:
    failing = submit(
        client, {"kind": "continuation", "params": REFERENCE, "v_min": 10.0, "v_max": 20.0}
    )
    other = submit(client, SWEEP)
    failed = wait_for(client, failing["id"], "failed")
    assert "ConvergenceError" in failed["error"] and "between 10.0 and 20.0" in failed["error"]
    end = read_events(client, failing["id"])[-1]
    assert end["data"] == {"status": "failed", "records": 0, "error": failed["error"]}
    assert len(read_events(client, other["id"])) == 11
    assert client.get(f"/api/v1/jobs/{other['id']}").json()["status"] == "succeeded"
    assert client.get("/api/v1/health").status_code == 200


def test_continuation_job_from_the_hopf_point(client: TestClient) -> None:
    job = submit(
        client, {"kind": "continuation", "params": REFERENCE, "max_points": 4, "locus_step": 10.0}
    )
    assert job["progress"]["total"] == 1 + 11 + 4
    events = read_events(client, job["id"])
    hopf = events[0]["data"]
    stationary = [e["data"] for e in events if e["data"].get("type") == "stationary"]
    orbits = [e["data"] for e in events if e["data"].get("type") == "orbit"]
    assert hopf["type"] == "hopf" and abs(hopf["value"] - 84.929066429) < 1e-6
    assert hopf["hopf_type"] == "supercritical"
    # The root locus: 40, 50, ... 140 m/s, stable exactly below the Hopf point.
    assert [p["value"] for p in stationary] == [40.0 + 10 * k for k in range(11)]
    assert [p["stable"] for p in stationary] == [p["value"] < hopf["value"] for p in stationary]
    assert len(orbits) == 4 and all(abs(o["value"] - hopf["value"]) < 1.0 for o in orbits)
    # The samples of view 3 (docs/figures.md) reach the orbit's peak (to their spacing).
    for orbit in orbits:
        assert max(abs(v) for v in orbit["orbit_yw1"]) == pytest.approx(orbit["peaks"][0], rel=5e-3)
        assert len(orbit["orbit_yw1"]) == len(orbit["orbit_dyw1"]) > 50
    result = client.get(f"/api/v1/jobs/{job['id']}/result").json()
    assert result["format"] == "bogie.continuation" and len(result["branch_periodic"]) == 4
    assert result["branch_stationary"] == stationary
    csv = client.get(f"/api/v1/jobs/{job['id']}/result?format=csv").text.splitlines()
    assert csv[0].startswith("branch,speed,period,symmetric,stable") and len(csv) == 5
    # The tree's records frame the branch; its points carry their branch id, and the exact
    # max |yw1| (at the zeros of dyw1) is at least the samples' largest |yw1|.
    branches = [e["data"] for e in events if e["data"].get("type") == "branch"]
    assert [b["branch"] for b in branches] == [0] and branches[0]["symmetric"]
    assert all(o["branch"] == 0 and o["symmetric"] for o in orbits)
    assert all(o["max_abs_yw1"] >= max(abs(v) for v in o["orbit_yw1"]) * (1 - 1e-9) for o in orbits)
    assert result["branches"][0]["end"]["reason"] == "budget"


def test_a_continuation_asked_for_a_branch_it_cannot_start_fails_saying_so(
    client: TestClient,
) -> None:
    job = submit(
        client,
        {
            "kind": "continuation",
            "params": REFERENCE,
            "v_max": 86.0,
            "max_points": 40,
            "locus_step": 10.0,
            "switch": "D",
        },
    )
    failed = wait_for(client, job["id"], "failed")
    assert "InputError" in failed["error"]
    assert "switch D: no symmetry-breaking point D on the 40 points computed" in failed["error"]
    # What it did compute is kept: the Hopf point, the locus and the branch to that point.
    body = client.get(f"/api/v1/jobs/{job['id']}/result").content
    result = json.loads(body)
    assert len(result["branch_periodic"]) == 40 and result["branches"][0]["branch"] == 0
    # Written record by record (the table of special points from light records: a fold
    # here), byte for byte the document assembled from the whole records.
    assert [p["kind"] for p in result["special_points"]] == ["fold"]
    stored = client.app.state.jobs  # type: ignore[attr-defined]
    records = [r for _, r in stored.records_after(job["id"], 0)]
    assert body == render(stored.get(job["id"]), records, "json")


def test_analysis_and_lyapunov_jobs(client: TestClient) -> None:
    analysis = submit(
        client,
        {"kind": "analysis", "params": REFERENCE, "speed": 95.0, "transient": 5.0, "record": 5.0},
    )
    lyapunov = submit(
        client,
        {
            "kind": "lyapunov",
            "params": REFERENCE,
            "speed": 95.0,
            "count": 2,
            "transient": 5.0,
            "duration": 5.0,
        },
    )
    a = read_events(client, analysis["id"])
    assert a[0]["data"]["format"] == "bogie.analysis" and a[-1]["data"]["status"] == "succeeded"
    assert a[0]["data"]["classification"]["kind"] == "periodic"
    assert abs(a[0]["data"]["spectrum"]["base_frequency"] - 3.195) < 0.05
    lines = client.get(f"/api/v1/jobs/{analysis['id']}/result?format=csv").text.splitlines()
    assert lines[0] == "section,t,yt,yw1" and len(lines) > 20
    b = read_events(client, lyapunov["id"])
    exponents = b[0]["data"]["lyapunov"]["exponents"]
    assert len(exponents) == 2 and exponents[0] > exponents[1]
    assert b[0]["data"]["format"] == "bogie.lyapunov"


def test_list_filter_and_page(client: TestClient) -> None:
    jobs = [submit(client, SWEEP | {"direction": "up", "v_end": 90.0}) for _ in range(3)]
    for job in jobs:
        wait_for(client, job["id"], "succeeded")
    page = client.get("/api/v1/jobs", params={"kind": "sweep", "limit": 2}).json()
    assert [j["id"] for j in page["jobs"]] == [jobs[2]["id"], jobs[1]["id"]]
    assert page["next_offset"] == 2
    nxt = client.get("/api/v1/jobs", params={"kind": "sweep", "limit": 2, "offset": 2}).json()
    assert nxt["jobs"][0]["id"] == jobs[0]["id"]
    failed = client.get("/api/v1/jobs", params={"status": "failed"}).json()["jobs"]
    assert all(j["status"] == "failed" for j in failed)
    assert client.get("/api/v1/jobs", params={"kind": "continuation"}).json()["jobs"] == [
        j
        for j in client.get("/api/v1/jobs", params={"limit": 500}).json()["jobs"]
        if j["kind"] == "continuation"
    ]


def test_a_calibration_out_of_reach_at_its_start_fails_as_a_job_saying_why(
    serial_client: TestClient,
) -> None:
    """Where the model cannot compute a target at the base values the job fails with the
    core's reason (the evaluation runs in the job, not in the request)."""
    body = {
        "kind": "calibration",
        "params": REFERENCE,
        "v_max": 85,
        "unknowns": [{"name": "kpy", "low": 1e6, "high": 1e7}],
        "targets": [{"quantity": "fold_speed", "value": 75}],
    }
    job = submit(serial_client, body)
    failed = wait_for(serial_client, job["id"], "failed")
    assert "InputError" in failed["error"]
    assert "the target fold_speed cannot be computed from the start" in failed["error"]


# The Hopf point of the reference bogie with kpy = 4e6 N/m and ksy = 2e5 N/m.
CALIBRATION = {
    "kind": "calibration",
    "params": REFERENCE,
    "unknowns": [
        {"name": "kpy", "low": 1e6, "high": 1e7},
        {"name": "ksy", "low": 5e4, "high": 5e5},
    ],
    "targets": [
        {"quantity": "hopf_speed", "value": 82.60632740567506},
        {"quantity": "hopf_frequency", "value": 2.681738100403957, "weight": 10},
    ],
}


def test_calibration_job_fits_two_parameters_as_python_does(client: TestClient) -> None:
    """On the pool (two workers): the evaluations stream as they are made, the first one too
    (made as the job runs, not at submission); the answer is Python's (serial), evaluation
    for evaluation."""
    from bogie.studies.calibrate import Calibration, CalibrationOptions, calibrate, request_record

    request = CalibrationOptions.model_validate(
        {k: v for k, v in CALIBRATION.items() if k != "kind"}
    )
    python = [i.as_dict() for i in calibrate(request)]
    assert isinstance(python[-1], dict) and python[-1]["type"] == "calibration"
    assert not isinstance(python[-1], Calibration)
    response = client.post("/api/v1/jobs", json=CALIBRATION)
    assert response.status_code == 201 and response.json()["records"] == 0
    job = response.json()
    events = read_events(client, job["id"])
    assert events[-1]["data"]["status"] == "succeeded"
    records = [e["data"] for e in events[:-1]]
    assert [r["type"] for r in records] == ["evaluation"] * (len(records) - 1) + ["calibration"]
    assert records == python
    result = client.get(f"/api/v1/jobs/{job['id']}/result").json()
    assert result["format"] == "bogie.calibration" and result["finished"] is True
    assert result["converged"] and result["unknowns"] == python[-1]["unknowns"]
    assert result["request"] == request_record(request)
    assert len(result["evaluations"]) == len(records) - 1
    assert all(abs(t["relative_error"]) < 1e-9 for t in result["targets"])
    fitted = {u["name"]: u["fitted"] for u in result["unknowns"]}
    assert fitted == {"kpy": pytest.approx(4e6, rel=1e-6), "ksy": pytest.approx(2e5, rel=1e-6)}
    rows = client.get(f"/api/v1/jobs/{job['id']}/result?format=csv").text.splitlines()
    assert rows[0] == (
        "index,purpose,cost,failure,kpy,ksy,hopf_speed,hopf_frequency,"
        "residual_hopf_speed,residual_hopf_frequency"
    )
    assert len(rows) == len(records)  # the header and one row per evaluation
