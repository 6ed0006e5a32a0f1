"""A first start on an empty numba cache (a fresh install; ``NUMBA_CACHE_DIR`` an empty
directory): the server answers at once, its health says the kernels are warming, with their
progress, then ready; a job submitted meanwhile is accepted, waits queued, and then computes
the same records as a job submitted once the kernels are warm."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest

import bogie
from bogie.studies.kernels import KERNEL_GROUPS
from tests.app.conftest import parse_events
from tests.app.live import LiveServer

pytestmark = pytest.mark.slow  # the kernels are compiled: some 20 s of two cores
SWEEP = {"kind": "sweep", "v_start": 90.0, "v_end": 91.0, "dv": 0.5, "direction": "both",
         "transient": 1.0, "record": 2.0}  # fmt: skip


def test_a_job_submitted_while_the_kernels_warm_up_waits_and_then_runs(tmp_path: Path) -> None:
    server = LiveServer(tmp_path / "jobs.sqlite", NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    server.start()
    try:
        with server.client() as http:
            health = http.get("/api/v1/health")
            assert health.status_code == 200
            first = health.json()
            assert first["status"] == "ok" and first["version"] == bogie.__version__
            total = len(KERNEL_GROUPS)
            assert first["kernels"]["state"] == "warming"
            assert first["kernels"]["total"] == total and 0 <= first["kernels"]["done"] < total

            submitted = http.post("/api/v1/jobs", json=SWEEP)
            assert submitted.status_code == 201
            job = http.get(f"/api/v1/jobs/{submitted.json()['id']}").json()
            after = http.get("/api/v1/health").json()["kernels"]
            assert job["status"] == "queued" and after["state"] == "warming"

            seen: list[dict[str, Any]] = []
            deadline = time.monotonic() + 600
            while time.monotonic() < deadline:
                answer = http.get("/api/v1/health")
                assert answer.status_code == 200 and answer.json()["status"] == "ok"
                seen.append(answer.json()["kernels"])
                if seen[-1]["state"] == "ready":
                    break
                time.sleep(0.2)
            done = [progress["done"] for progress in seen]
            assert done == sorted(done) and seen[-1]["done"] == total
            assert {p["state"] for p in seen[:-1]} <= {"warming"} and seen[-1]["state"] == "ready"

            with http.stream("GET", f"/api/v1/jobs/{job['id']}/events") as response:
                events = parse_events(response.iter_lines())
            assert events[-1]["event"] == "end" and events[-1]["data"]["status"] == "succeeded"
            # The same job submitted now, the kernels warm: the same records.
            warm = http.post("/api/v1/jobs", json=SWEEP).json()
            with http.stream("GET", f"/api/v1/jobs/{warm['id']}/events") as response:
                warm_events = parse_events(response.iter_lines())
            assert warm_events[-1]["data"]["status"] == "succeeded"
            # (in another order maybe: the up and down sweeps run at the same time)
            records, warm_records = (sorted((e["data"] for e in found[:-1]),
                                            key=lambda r: (r["direction"], r["index"]))
                                     for found in (events, warm_events))  # fmt: skip
            assert len(records) == 6 and records == warm_records
            # The cache given was filled (the repository's own was not the one used).
            assert any((tmp_path / "cache").rglob("*integrate_compiled*.nbi"))
    finally:
        server.stop()
