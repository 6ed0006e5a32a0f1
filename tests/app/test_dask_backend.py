"""The service on a Dask cluster (``BOGIE_DASK_SCHEDULER``): a real LocalCluster of two worker
processes computes the jobs; the records are the core's, a cancelled job stops its tasks."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from app.jobs.service import finite_json
from app.main import create_app
from app.settings import load_settings
from bogie import presets
from bogie.studies.sweep import SweepOptions, record_to_dict, sweep
from tests.app.conftest import BASE_URL, read_events, submit

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    from distributed import LocalCluster

    # A free port for the scheduler's HTTP server (None still takes 8787: two clusters at
    # once, as under pytest-xdist, would warn, and warnings are errors here).
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as cluster:
        yield cluster


def test_jobs_run_on_the_cluster(cluster: Any, tmp_path: Path) -> None:
    settings = load_settings(
        database=tmp_path / "jobs.sqlite", dask_scheduler=cluster.scheduler_address
    )
    with TestClient(create_app(settings), base_url=BASE_URL) as client:
        assert client.app.state.jobs.executor.workers == 2  # type: ignore[attr-defined]
        job = submit(
            client,
            {
                "kind": "sweep",
                "v_start": 90.0,
                "v_end": 92.0,
                "dv": 0.5,
                "direction": "both",
                "transient": 1.0,
                "record": 1.0,
            },
        )
        events = read_events(client, job["id"])
        assert events[-1]["data"]["status"] == "succeeded"
        expected = [
            finite_json(record_to_dict(r, ("yt", "yw1")))
            for r in sweep(
                presets.get(presets.DEFAULT),
                SweepOptions(
                    v_start=90.0, v_end=92.0, dv=0.5, direction="both", transient=1.0, record=1.0
                ),
            )
        ]
        key = lambda r: (r["direction"], r["index"])  # noqa: E731
        assert sorted((e["data"] for e in events[:-1]), key=key) == sorted(expected, key=key)

        long = submit(client, {"kind": "sweep", "v_start": 80.0, "v_end": 120.0, "dv": 0.05})
        read_events(client, long["id"], stop_after=3)
        assert client.delete(f"/api/v1/jobs/{long['id']}").json()["status"] == "cancelled"
        from distributed import Client

        # A connection of its own, given time: under the full suite's load the default 30 s
        # was once too short.
        with Client(cluster, timeout=120) as dask:
            deadline = time.monotonic() + 20
            while any(dask.processing().values()) and time.monotonic() < deadline:
                time.sleep(0.05)
            assert not any(dask.processing().values())  # its tasks stopped


def test_a_sweep_on_the_cluster_follows_the_sequential_path(cluster: Any, tmp_path: Path) -> None:
    from bogie.studies.sweep import SweepResult
    from tests.bogie.test_path_true_sweeps import motion_differences, sequential

    settings = load_settings(
        database=tmp_path / "jobs.sqlite", dask_scheduler=cluster.scheduler_address
    )
    with TestClient(create_app(settings), base_url=BASE_URL) as client:
        job = submit(
            client,
            {
                "kind": "sweep",
                "params": {"preset": "gao2012"},
                "v_start": 140.0,
                "v_end": 110.0,
                "dv": -0.5,
                "direction": "down",
            },
        )
        assert read_events(client, job["id"])[-1]["data"]["status"] == "succeeded"
        document = client.get(f"/api/v1/jobs/{job['id']}/result").json()
    assert not motion_differences(
        sequential("gao2012", "down"), SweepResult.from_dict(document).records
    )
    assert [c["first_speed"] for c in document["chunks"]] == [140.0, 125.0]
