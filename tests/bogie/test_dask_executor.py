"""The Dask backend on a real LocalCluster (two worker processes): the same records as the
sequential sweep, errors that reach the caller, streams that stop their tasks."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from bogie.dynamics.dask_executor import DaskExecutor
from bogie.dynamics.executors import Cancelled
from bogie.dynamics.sweep import sweep_values
from bogie.errors import InputError
from bogie.studies import registry
from bogie.studies.sweep import SweepOptions, sweep
from tests.bogie.test_sweep import REFERENCE, _same, breaker_spec

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    from distributed import Client, LocalCluster

    # A free port for the scheduler's HTTP server (None still takes 8787: two clusters at
    # once, as under pytest-xdist, would warn, and warnings are errors here).
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def _idle(client: Any, timeout: float = 20.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not any(client.processing().values()):
            return True
        time.sleep(0.05)
    return False


def test_a_sweep_on_the_cluster_is_the_sequential_sweep(client: Any) -> None:
    executor = DaskExecutor(client)
    assert executor.workers == 2  # so one chunk per direction: the sequential sweep
    options = SweepOptions(
        v_start=90.0,
        v_end=93.0,
        dv=0.5,
        direction="both",
        transient=1.0,
        record=2.0,
        disturbance={"yw1": 0.012},
    )
    sequential = list(sweep(REFERENCE, options))
    distributed = list(sweep(REFERENCE, options, executor=executor))
    key = lambda r: (r.direction, r.index)  # noqa: E731
    assert _same(sorted(sequential, key=key), sorted(distributed, key=key))
    for a, b in zip(sorted(sequential, key=key), sorted(distributed, key=key), strict=True):
        assert np.array_equal(a.final_state, b.final_state)  # bit for bit


def test_an_attractor_map_and_a_basin_on_the_cluster_are_the_ones_made_here(client: Any) -> None:
    """The ensemble's starts in chunks on the cluster's workers: the same records, bit for
    bit, as in this process."""
    executor = DaskExecutor(client)
    for name, request in (
        ("attractors", {"v_start": 80.0, "v_end": 130.0, "dv": 50.0, "starts": 10}),
        ("basin", {"speed": 80.0, "resolution": 4}),
    ):
        study = registry.get(name)
        options = study.parse(request)
        assert list(study.run(options, executor)) == list(study.run(options)), name


def test_task_errors_reach_the_caller(client: Any) -> None:
    spec = breaker_spec(integrator={"method": "no-such-method"})
    with pytest.raises(InputError, match="method"):
        list(
            sweep_values(
                spec, [-0.4, -0.3], "up", executor=DaskExecutor(client), chunks_per_direction=2
            )
        )
    assert _idle(client)


def test_closing_a_stream_stops_its_tasks(client: Any) -> None:
    spec = breaker_spec(transient=20.0, record=10.0)
    values = np.linspace(-0.4, -0.1, 40).tolist()
    stream = sweep_values(spec, values, "up", executor=DaskExecutor(client), chunks_per_direction=2)
    next(stream)
    stream.close()
    assert _idle(client)  # the tasks stopped at their next item
    again = list(sweep_values(spec, [-0.4, -0.3], "up", executor=DaskExecutor(client)))
    assert [r.index for r in again] == [0, 1]


def test_a_stop_event_cancels_the_stream(client: Any) -> None:
    stop = threading.Event()
    spec = breaker_spec(transient=20.0, record=10.0)
    from bogie.dynamics.executors import Task
    from bogie.dynamics.sweep import follow

    stream = DaskExecutor(client).stream(
        [Task(follow, (spec, tuple(np.linspace(-0.4, -0.1, 40)), "up"))], stop=stop
    )
    next(stream)
    stop.set()
    with pytest.raises(Cancelled):
        next(stream)
    assert _idle(client)
