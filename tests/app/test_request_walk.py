"""The walk of one sweep request from the HTTP body to the kernels, counted: validated once,
its cost computed once (the limits and the run's CPU budget read the same), its path of speeds
built once for the work (its cost and its run share it) beside the one its validation's rule
check builds. A job the service did not submit itself (one resumed after a restart) is read
from the store once, the same way."""

from __future__ import annotations

import time
from typing import Any

import pytest
from fastapi.testclient import TestClient

import bogie.studies.sweep as sweep_module
from app.jobs.service import JobService
from app.jobs.store import InMemoryJobStore
from app.main import create_app
from app.settings import load_settings
from bogie.dynamics.executors import SerialExecutor
from bogie.studies.sweep import SweepOptions
from tests.app.conftest import BASE_URL

SWEEP = {"kind": "sweep", "v_start": 90.0, "v_end": 91.0, "dv": 0.5, "transient": 1, "record": 1}


def test_a_sweep_is_validated_costed_and_gridded_once_on_its_way_to_the_kernels(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    counts = {"speed_grid": 0, "paths": 0, "cost": 0}
    speed_grid, speeds, cost = sweep_module.speed_grid, SweepOptions.speeds, JobService.cost

    def counted_grid(*args: Any) -> Any:
        counts["speed_grid"] += 1
        return speed_grid(*args)

    def counted_speeds(self: SweepOptions) -> tuple[float, ...]:
        counts["paths"] += 1
        return speeds.func(self)  # type: ignore[attr-defined, no-any-return]

    def counted_cost(self: JobService, kind: str, options: Any) -> Any:
        counts["cost"] += 1
        return cost(self, kind, options)

    monkeypatch.setattr(sweep_module, "speed_grid", counted_grid)  # (the rule check's too)
    monkeypatch.setattr(SweepOptions, "speeds", sweep_module.cached_property(counted_speeds))
    SweepOptions.speeds.__set_name__(SweepOptions, "speeds")
    monkeypatch.setattr(JobService, "cost", counted_cost)
    app = create_app(load_settings(workers=1), store=InMemoryJobStore(), executor=SerialExecutor())
    with TestClient(app, base_url=BASE_URL) as client:
        job = client.post("/api/v1/jobs", json=SWEEP).json()
        for _ in range(600):
            status = client.get(f"/api/v1/jobs/{job['id']}").json()["status"]
            if status in ("succeeded", "failed"):
                break
            time.sleep(0.02)
        assert status == "succeeded"
        assert counts == {"speed_grid": 2, "paths": 1, "cost": 1}
        # Read from the store, as after a restart: once more, each.
        jobs = client.app.state.jobs  # type: ignore[attr-defined]
        options, found = jobs._read(jobs.get(job["id"]))
        assert options.grid() == [90.0, 90.5, 91.0] and found.progress == 3  # (up only)
        assert counts == {"speed_grid": 4, "paths": 2, "cost": 2}
