"""Resuming interrupted jobs (a server stopped in the middle of them), on the SQLite store:
the records after the stored ones are exactly those the uninterrupted job would have produced.
Also: the queue limit, and a numerical failure that fails its job."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from fastapi.testclient import TestClient

from app.jobs.service import finite_json
from app.jobs.store import InMemoryJobStore, SQLiteJobStore
from app.main import create_app
from app.settings import load_settings
from bogie import presets
from bogie.dynamics.executors import SerialExecutor
from bogie.studies import registry
from bogie.studies.calibrate import calibrate
from bogie.studies.sweep import record_to_dict, sweep
from tests.app.conftest import BASE_URL, read_events, submit, wait_for

# The stand-in bogie of docs/model.md section 7 (the default preset is the paper's, gao2012).
REFERENCE = {"preset": "reference"}


def _interrupted(database: Path, kind: str, spec: Any, records: list[Any]) -> str:
    """A job as a killed server leaves it: running, with its first records stored."""
    store = SQLiteJobStore(database)
    job = store.create(
        kind,
        {"kind": kind, **spec.model_dump(mode="json")},
        total=registry.get(kind).cost(spec).progress,
    )
    for record in records:
        store.append(job.id, record)
    store.update(job.id, status="running", started=time.time())
    return job.id


def _resumed(database: Path, job_id: str, after: int) -> tuple[list[Any], dict[str, Any]]:
    """A server started on ``database`` resumes the job: its events after record ``after``
    and its result."""
    app = create_app(load_settings(database=database, workers=1), executor=SerialExecutor())
    with TestClient(app, base_url=BASE_URL) as client:
        end = read_events(client, job_id, last_event_id=after)
        return end, client.get(f"/api/v1/jobs/{job_id}/result").json()


def test_a_sweep_resumed_on_request_continues_exactly(tmp_path: Path) -> None:
    spec = registry.get("sweep").options(
        params=REFERENCE,
        v_start=90.0,
        v_end=92.0,
        dv=0.5,
        direction="both",
        transient=1.0,
        record=1.0,
    )
    full = [
        finite_json(record_to_dict(r, ("yt", "yw1"))) for r in sweep(presets.get("reference"), spec)
    ]
    assert [r["direction"] for r in full] == ["up"] * 5 + ["down"] * 5
    database = tmp_path / "jobs.sqlite"
    job_id = _interrupted(database, "sweep", spec, full[:7])  # all "up", two "down"

    settings = load_settings(database=database, workers=1, resume_interrupted=False)
    with TestClient(create_app(settings, executor=SerialExecutor()), base_url=BASE_URL) as client:
        job = client.get(f"/api/v1/jobs/{job_id}").json()
        assert job["status"] == "interrupted" and job["records"] == 7
        assert read_events(client, job_id)[-1]["data"]["status"] == "interrupted"
        partial = client.get(f"/api/v1/jobs/{job_id}/result").json()
        assert partial["job"]["complete"] is False and len(partial["records"]) == 7
        resumed = client.post(f"/api/v1/jobs/{job_id}/resume")
        assert resumed.status_code == 200 and resumed.json()["status"] == "queued"
        wait_for(client, job_id, "succeeded")
        rest = read_events(client, job_id, last_event_id=7)
        assert [int(e["id"]) for e in rest[:-1]] == [8, 9, 10]
        records = client.get(f"/api/v1/jobs/{job_id}/result").json()["records"]
        again = client.post(f"/api/v1/jobs/{job_id}/resume")
        assert again.status_code == 409 and "succeeded job cannot resume" in again.text
    # Warm-started from the last stored state: bit for bit the uninterrupted sweep.
    assert records == full


def test_a_refined_sweep_resumes_in_its_refinement(tmp_path: Path) -> None:
    # The onset of hunting between 86 and 88 m/s located to 0.25 m/s; the job stopped after
    # the grid and the first refinement point.
    spec = registry.get("sweep").options(
        params=REFERENCE, v_start=84.0, v_end=88.0, dv=2.0, transient=1.0, record=2.0, refine=0.25
    )
    full = [
        finite_json(record_to_dict(r, ("yt", "yw1"))) for r in sweep(presets.get("reference"), spec)
    ]
    grid = [r for r in full if not r["refined"]]
    assert [r["speed"] for r in grid] == [84.0, 86.0, 88.0] and len(full) > len(grid) + 1
    assert all(r["refined"] for r in full[3:])
    database = tmp_path / "jobs.sqlite"
    job_id = _interrupted(database, "sweep", spec, full[:4])
    end, result = _resumed(database, job_id, after=4)
    assert end[-1]["data"]["status"] == "succeeded"
    assert result["records"] == full
    assert result["transitions"]
    # Each change of classification located (amplitude jumps within a label are not bisected).
    label = {r["speed"]: r["classification"]["label"] for r in full}
    changes = [t for t in result["transitions"] if label[t["before"]] != label[t["after"]]]
    assert changes and all(t["after"] - t["before"] <= 0.25 for t in changes)


def test_a_continuation_resumes_at_start_without_repeating_a_point(tmp_path: Path) -> None:
    spec = registry.get("continuation").options(params=REFERENCE, max_points=4, locus_step=25.0)
    full = [finite_json(r) for r in registry.get("continuation").records(spec)]  # type: ignore[misc]
    assert [r["type"] for r in full] == (
        ["hopf"] + ["stationary"] * 5 + ["branch"] + ["orbit"] * 4 + ["branch_end"]
    )
    database = tmp_path / "jobs.sqlite"
    job_id = _interrupted(database, "continuation", spec, full[:8])
    end, result = _resumed(database, job_id, after=8)
    assert [int(e["id"]) for e in end[:-1]] == [9, 10, 11, 12]
    assert end[-1]["data"]["status"] == "succeeded"
    assert [result["hopf"], *result["branch_stationary"], *result["branch_periodic"]] == [
        r for r in full if r["type"] not in ("branch", "branch_end")
    ]


def test_a_calibration_resumes_from_its_stored_evaluations(tmp_path: Path) -> None:
    spec = registry.get("calibration").options(
        params=REFERENCE,
        unknowns=[{"name": "kpy", "low": 1e6, "high": 1e7}],
        targets=[{"quantity": "hopf_speed", "value": 86.0}],
    )
    full = [finite_json(item.as_dict()) for item in calibrate(spec)]
    assert len(full) > 6 and full[-1]["type"] == "calibration"
    database = tmp_path / "jobs.sqlite"
    job_id = _interrupted(database, "calibration", spec, full[:5])
    end, result = _resumed(database, job_id, after=5)
    assert end[-1]["data"]["status"] == "succeeded"
    assert [e["data"] for e in end[:-1]] == full[5:]
    assert result["unknowns"] == full[-1]["unknowns"] and result["finished"]


def test_a_full_queue_answers_503(tmp_path: Path) -> None:
    settings = load_settings(
        database=tmp_path / "x.sqlite", workers=1, max_running_jobs=1, max_queued_jobs=1
    )
    # Hunting speeds (slow to integrate, unlike the stationary ones): some 7 s of work.
    long = {
        "kind": "sweep",
        "params": REFERENCE,
        "v_start": 100.0,
        "v_end": 120.0,
        "dv": 0.1,
        "record": 20.0,
    }
    app = create_app(settings, store=InMemoryJobStore(), executor=SerialExecutor())
    with TestClient(app, base_url=BASE_URL) as client:
        running = submit(client, long)
        wait_for(client, running["id"], "running")
        waiting = submit(client, long)
        refused = client.post("/api/v1/jobs", json=long)
        assert refused.status_code == 503 and refused.headers["retry-after"] == "30"
        assert "1 jobs are waiting" in refused.json()["detail"]
        assert client.delete(f"/api/v1/jobs/{waiting['id']}").json()["status"] == "cancelled"
        assert client.delete(f"/api/v1/jobs/{running['id']}").json()["status"] == "cancelled"


def test_a_numerical_failure_fails_an_analysis_with_its_reason(
    serial_client: TestClient,
) -> None:
    # A roll-angle parameter of 1000 turns the contact angle through the poles of its tangent
    # within a fraction of a millimetre: the normal force is unbounded, no step meets the
    # error test.
    job = submit(
        serial_client,
        {
            "kind": "analysis",
            "speed": 1000.0,
            "transient": 1.0,
            "record": 1.0,
            "params": {"overrides": {"sigma": 1e3}},
            "disturbance": {"yw1": 1.0},
        },
    )
    end = read_events(serial_client, job["id"])
    assert end[-1]["data"]["status"] == "failed"
    assert "IntegrationError" in end[-1]["data"]["error"]
    assert "step size underflow" in end[-1]["data"]["error"]
    assert end[0]["data"]["status"] == "step_size_underflow"  # the partial record is kept
