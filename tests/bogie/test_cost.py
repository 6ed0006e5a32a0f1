"""The studies' cost models see what the work costs: the method, the tolerances, a sweep's
refinement and its parallel chunks' warm-up, the Lyapunov interval, the sample rate, and the
values a job stores. (How close the estimates come to measurements: bench/bench_cost.py.)"""

from __future__ import annotations

from typing import Any

import pytest

from bogie.dynamics.tableaux import METHODS
from bogie.studies import registry
from bogie.studies.cost import METHOD_COST
from bogie.studies.registry import Cost

SWEEP: dict[str, Any] = {"v_start": 60.0, "v_end": 130.0, "dv": 0.5}
INTEGRATING: dict[str, dict[str, Any]] = {  # the studies that integrate, each with a valid request
    "simulate": {"speed": 100.0, "t_end": 10.0},
    "sweep": SWEEP,
    "analysis": {"speed": 100.0, "lyapunov": 2},
    "lyapunov": {"speed": 100.0},
}


def cost(kind: str, workers: int = 1, **request: Any) -> Cost:
    study = registry.get(kind)
    return study.cost(study.options.model_validate(request), workers)


@pytest.mark.parametrize("kind", INTEGRATING)
def test_the_estimate_grows_as_the_tolerances_tighten(kind: str) -> None:
    request = INTEGRATING[kind]
    for method in METHODS:
        by_rtol = [
            cost(kind, **request, method=method, rtol=rtol).cpu_seconds
            for rtol in (1e-4, 1e-6, 1e-8, 1e-10, 1e-12)
        ]
        assert by_rtol == sorted(by_rtol) and len(set(by_rtol)) == len(by_rtol), by_rtol
        by_atol = [
            cost(kind, **request, method=method, rtol=1e-12, atol=atol).cpu_seconds
            for atol in (1e-6, 1e-9, 1e-12, 1e-14)
        ]
        assert by_atol == sorted(by_atol) and len(set(by_atol)) == len(by_atol), by_atol


@pytest.mark.parametrize("kind", INTEGRATING)
def test_the_estimate_counts_the_method(kind: str) -> None:
    """Each pair has a measured cost; DOPRI5 costs more than DOP853 at the default
    tolerances, and gains more from a looser one (its steps grow faster with the tolerance:
    a lower order)."""
    assert set(METHOD_COST) == set(METHODS)
    request = INTEGRATING[kind]
    dop5, dop853 = (cost(kind, **request, method=m).cpu_seconds for m in ("DOP5", "DOP853"))
    assert dop5 > 1.2 * dop853
    loose: dict[str, Any] = {"rtol": 1e-5, "atol": 1e-9}
    gain = {
        m: cost(kind, **request, method=m).cpu_seconds
        / cost(kind, **request, method=m, **loose).cpu_seconds
        for m in METHODS
    }
    assert gain["DOP5"] > gain["DOP853"] > 1


def test_a_refined_sweep_costs_more_the_finer_its_width_and_stores_its_records() -> None:
    plain = cost("sweep", **SWEEP)
    widths = (0.4, 0.1, 0.01, 1e-4)
    refined = [cost("sweep", **SWEEP, refine=width) for width in widths]
    cpu = [plain.cpu_seconds] + [c.cpu_seconds for c in refined]
    assert cpu == sorted(cpu) and len(set(cpu)) == len(cpu), cpu
    stored = [plain.samples] + [c.samples for c in refined]
    assert stored == sorted(stored) and len(set(stored)) == len(stored)
    assert [c.progress for c in refined] == sorted(c.progress for c in refined)
    # Bisection halves the step: a width of the step or more refines nothing.
    assert cost("sweep", **SWEEP, refine=0.5).cpu_seconds == plain.cpu_seconds
    # Its changes are bounded by the grid's intervals: two speeds hold one change at most.
    two: dict[str, Any] = {"v_start": 100.0, "v_end": 101.0, "dv": 1.0}
    halvings = 10  # 1 m/s to 1/1024 m/s
    assert cost("sweep", **two, refine=2.0**-halvings).progress <= 2 + halvings


def test_the_warmup_of_parallel_chunks_is_counted() -> None:
    """A sweep on more workers runs in more chunks, each after the first ``warmup`` speeds
    before its own and its first speed again on the true path: the estimate grows with the
    workers and with the warm-up, and on one worker (one chunk) the warm-up costs nothing."""
    one = cost("sweep", 1, **SWEEP, warmup=3).cpu_seconds
    assert cost("sweep", 1, **SWEEP, warmup=20).cpu_seconds == one
    by_workers = [cost("sweep", workers, **SWEEP, warmup=3).cpu_seconds for workers in (1, 2, 8)]
    assert by_workers == sorted(by_workers) and len(set(by_workers)) == 3, by_workers
    by_warmup = [cost("sweep", 8, **SWEEP, warmup=w).cpu_seconds for w in (0, 3, 10, 50)]
    assert by_warmup == sorted(by_warmup) and len(set(by_warmup)) == 4, by_warmup
    assert by_warmup[0] > one  # no warm-up: the seams still cost
    cold = {**SWEEP, "warm_start": False}  # no path, no seams
    assert cost("sweep", 8, **cold, warmup=0).cpu_seconds == cost("sweep", 1, **cold).cpu_seconds
    # Both directions share the workers: half as many chunks each.
    both = {**SWEEP, "direction": "both"}
    assert cost("sweep", 2, **both).cpu_seconds == 2 * cost("sweep", 1, **SWEEP).cpu_seconds


def test_the_lyapunov_interval_and_duration_and_the_sample_rate_are_counted() -> None:
    for kind, length in (("lyapunov", "duration"), ("analysis", "record")):
        base: dict[str, Any] = {"speed": 100.0, "transient": 0.0, length: 20.0}
        if kind == "analysis":
            base["lyapunov"] = 2
        by_interval = [cost(kind, **base, interval=i).cpu_seconds for i in (2.0, 0.5, 0.05, 0.01)]
        assert by_interval == sorted(by_interval) and len(set(by_interval)) == 4, by_interval
        longer = cost(kind, **{**base, length: 40.0}).cpu_seconds
        if kind == "analysis":
            assert longer == pytest.approx(2 * cost(kind, **base).cpu_seconds)
        else:  # (plus the classified motion, its first CLASSIFIED_SECONDS: affine beyond)
            by_duration = [cost(kind, **{**base, length: d}).cpu_seconds for d in (40, 80, 120)]
            assert by_duration[2] - by_duration[1] == pytest.approx(by_duration[1] - longer)
            assert by_duration[1] < 2 * longer
    by_rate = [cost("analysis", speed=100.0, sample_rate=r).cpu_seconds for r in (10, 1e3, 1e5)]
    assert by_rate == sorted(by_rate) and len(set(by_rate)) == 3
    simulated = [cost("simulate", speed=100.0, t_end=10.0, sample_rate=r) for r in (0, 1e3, 1e5)]
    assert [c.cpu_seconds for c in simulated] == sorted(c.cpu_seconds for c in simulated)
    assert [c.samples for c in simulated] == [0, 14 * 1e4, 14 * 1e6]


def test_a_sweep_counts_the_section_points_it_stores() -> None:
    """A sweep stores its section points: more for a longer record, more kept components,
    more speeds, and faster ones (more hunting periods a second)."""
    plain = cost("sweep", **SWEEP).samples
    assert cost("sweep", **SWEEP, record=50.0).samples > 5 * plain
    assert cost("sweep", **SWEEP, keep=["yt", "yw1", "dyw1", "pst"]).samples > 1.5 * plain
    assert cost("sweep", **{**SWEEP, "dv": 0.05}).samples > 9 * plain
    assert cost("sweep", **{**SWEEP, "direction": "both"}).samples == 2 * plain
    slow = cost("sweep", v_start=10.0, v_end=20.0, dv=1.0, record=100.0).samples
    fast = cost("sweep", v_start=100.0, v_end=110.0, dv=1.0, record=100.0).samples
    assert fast > 5 * slow


def test_the_branches_cost_by_their_points_and_the_root_locus_by_its_speeds() -> None:
    by_points = [cost("continuation", max_points=p).cpu_seconds for p in (100, 600, 2000)]
    assert by_points == sorted(by_points) and by_points[2] > 3 * by_points[1]
    by_step = [cost("stationary", locus_step=step).cpu_seconds for step in (10.0, 1.0, 0.1)]
    assert by_step == sorted(by_step) and by_step[0] > 0  # modelled: the service gives a budget
