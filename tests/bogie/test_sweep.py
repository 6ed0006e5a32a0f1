"""Parameter sweeps: a known symmetry breaking, parallel against sequential, cancellation."""

from __future__ import annotations

import json
import math
import multiprocessing
import time
from dataclasses import replace

import numpy as np
import pytest
from pydantic import ValidationError

import bogie
from bogie.dynamics import Section
from bogie.dynamics.classify import ClassifyOptions
from bogie.dynamics.executors import ProcessExecutor, SerialExecutor
from bogie.dynamics.sweep import (
    SEAM_TOLERANCE,
    SweepSpec,
    plan_chunks,
    refine_transitions,
    refinement_width,
    seam_distance,
    sweep_values,
)
from bogie.errors import InputError
from bogie.studies.sweep import SweepOptions, SweepResult, record_to_dict, speed_grid, sweep
from tests.bogie.systems import SYMMETRY_BREAKER, linear_system

REFERENCE = bogie.presets.get("reference")


def breaker_spec(**changes: object) -> SweepSpec:
    values = dict(
        system=SYMMETRY_BREAKER,
        base_vector=np.array([0.0]),
        parameter_index=0,
        disturbance=np.array([1.0, 0.0, 0.01]),
        transient=300.0,
        record=40.0,
        section=Section.zero_of(3, index=1, side_index=0),
        keep=(0, 2),
        integrator={"rtol": 1e-10, "atol": 1e-12},
    )
    values.update(changes)
    return SweepSpec(**values)  # type: ignore[arg-type]


def test_sweep_finds_the_symmetry_breaking_at_the_pitchfork() -> None:
    # Cold starts from z = 0.01: a warm start would carry z ~ 1e-180 from the symmetric side
    # (the symmetric subspace is invariant) and take thousands of time units to leave it.
    mus = np.round(np.arange(-0.45, 0.46, 0.1), 10)
    records = list(sweep_values(breaker_spec(warm_start=False), mus, "up"))
    assert [r.value for r in records] == sorted(mus)
    for record in records:
        c = record.classification
        assert c.kind == "periodic" and c.points == (1, 1), (record.value, c)
        assert c.symmetric == (record.value < 0), (record.value, c)
        # On its circle of radius 1 the cycle turns at unit angular speed: T = 2 pi.
        assert record.period == pytest.approx(2.0 * math.pi, rel=1e-8)
        if record.value > 0:
            # Sigma1 sits at x = z + 1 with z = +-sqrt(mu) (either branch of the pitchfork).
            z = record.section1[:, 1].mean()
            assert abs(z) == pytest.approx(math.sqrt(record.value), rel=1e-4)
            assert record.section1[:, 0] == pytest.approx(z + 1.0, abs=1e-6)
    result_transitions = [
        (t.before, t.after, t.label)
        for t in bogie.dynamics.classify.find_transitions(
            [r.value for r in records], [r.classification for r in records]
        )
    ]
    assert result_transitions == [(-0.05, 0.05, "symmetry breaking")]


def test_down_sweep_runs_the_grid_backwards_and_both_runs_both() -> None:
    mus = [-0.4, -0.3, -0.2]
    down = list(sweep_values(breaker_spec(transient=50.0, record=20.0), mus, "down"))
    assert [r.value for r in down] == [-0.2, -0.3, -0.4] and [r.index for r in down] == [0, 1, 2]
    both = list(sweep_values(breaker_spec(transient=50.0, record=20.0), mus, "both"))
    assert sorted((r.direction, r.index) for r in both) == sorted(
        [("up", k) for k in range(3)] + [("down", k) for k in range(3)]
    )


def test_plan_chunks_covers_the_path_with_warmup() -> None:
    path = list(range(10))
    plan = plan_chunks(path, 3, warmup=2)
    assert [p[1] for p in plan] == [0, 3, 7]
    assert plan[0] == (tuple(range(0, 3)), 0, 0)
    assert plan[1] == (tuple(range(1, 7)), 3, 2)
    assert plan_chunks(path, 1, warmup=2) == [(tuple(path), 0, 0)]


def _same(a: list, b: list) -> bool:
    return len(a) == len(b) and all(
        x.value == y.value
        and x.direction == y.direction
        and np.array_equal(x.section1, y.section1)
        and np.array_equal(x.section2, y.section2)
        and np.array_equal(x.final_state, y.final_state)
        and x.classification == y.classification
        for x, y in zip(a, b, strict=True)
    )


@pytest.fixture(scope="module")
def pool() -> ProcessExecutor:
    executor = ProcessExecutor(2)
    yield executor
    executor.close()


def test_one_chunk_on_worker_processes_is_the_sequential_sweep(pool: ProcessExecutor) -> None:
    options = SweepOptions(
        v_start=95.0, v_end=100.0, dv=1.0, transient=1.0, record=2.0, disturbance={"yw1": 0.012}
    )
    sequential = list(sweep(REFERENCE, options))
    spec_speeds = speed_grid(95.0, 100.0, 1.0)
    from bogie.studies.sweep import bogie_sweep_spec

    spec = bogie_sweep_spec(REFERENCE, options)
    parallel = list(
        sweep_values(spec, spec_speeds.tolist(), "up", executor=pool, chunks_per_direction=1)
    )
    assert _same(sequential, parallel)


def test_two_chunks_match_the_sequential_sweep_where_the_attractor_is_unique(
    pool: ProcessExecutor,
) -> None:
    # 88 to 97 m/s: above the Hopf speed the symmetric hunting cycle is the one attractor that
    # a 12 mm disturbance reaches (from 98 m/s on it lands on a larger, asymmetric one); the
    # chunks after the first start 3 speeds early, from that disturbance.
    options = SweepOptions(
        v_start=88.0, v_end=97.0, dv=1.0, transient=3.0, record=4.0, disturbance={"yw1": 0.012}
    )
    sequential = list(sweep(REFERENCE, options))
    chunked = list(sweep(REFERENCE, options, executor=pool))
    assert [r.value for r in chunked] == [r.value for r in sequential]
    for a, b in zip(sequential, chunked, strict=True):
        assert a.classification.label == b.classification.label == "periodic 1/1, symmetric"
        assert np.allclose(a.section1.mean(axis=0), b.section1.mean(axis=0), rtol=1e-6)
        # Amplitudes are maxima over the step ends (yt: exact, at the crossings; yw1: to ~1e-4).
        assert np.allclose(a.amplitudes, b.amplitudes, rtol=1e-4)


def test_closing_the_generator_stops_the_workers() -> None:
    others = {child.pid for child in multiprocessing.active_children()}  # e.g. the pool fixture
    options = SweepOptions(
        v_start=90.0,
        v_end=130.0,
        dv=0.1,
        direction="both",
        transient=3.0,
        record=5.0,
        disturbance={"yw1": 0.012},
    )
    records = sweep(REFERENCE, options, workers=2)
    first = next(records)
    assert first.direction in ("up", "down")
    workers = [c for c in multiprocessing.active_children() if c.pid not in others]
    assert len(workers) == 2
    started = time.perf_counter()
    records.close()
    assert time.perf_counter() - started < 10.0
    deadline = time.perf_counter() + 10.0
    while any(w.is_alive() for w in workers) and time.perf_counter() < deadline:
        time.sleep(0.05)
    assert not any(w.is_alive() for w in workers)


def test_cancelled_stream_leaves_a_pool_usable(pool: ProcessExecutor) -> None:
    spec = breaker_spec(transient=20.0, record=10.0)
    stream = sweep_values(spec, np.linspace(-0.4, -0.1, 30).tolist(), "up", executor=pool)
    next(stream)
    stream.close()
    again = list(sweep_values(spec, [-0.4, -0.3], "up", executor=pool))
    assert [r.index for r in again] == [0, 1]


def test_worker_errors_reach_the_caller(pool: ProcessExecutor) -> None:
    spec = breaker_spec(integrator={"method": "no-such-method"})
    with pytest.raises(InputError, match="method"):
        list(sweep_values(spec, [-0.4, -0.3], "up", executor=pool, chunks_per_direction=2))


def test_cold_start_restarts_every_speed_from_the_disturbance() -> None:
    warm = list(sweep_values(breaker_spec(transient=5.0, record=10.0), [-0.4, -0.3], "up"))
    cold = list(
        sweep_values(breaker_spec(transient=5.0, record=10.0, warm_start=False), [-0.4, -0.3], "up")
    )
    assert np.array_equal(warm[0].final_state, cold[0].final_state)
    alone = list(sweep_values(breaker_spec(transient=5.0, record=10.0), [-0.3], "up"))
    assert np.array_equal(cold[1].final_state, alone[0].final_state)
    assert not np.array_equal(warm[1].final_state, cold[1].final_state)


def test_reference_low_speeds_are_stationary_and_the_json_is_the_documented_format() -> None:
    result = SweepResult(REFERENCE)
    options = SweepOptions(v_start=40.0, v_end=50.0, dv=5.0, transient=5.0, record=5.0)
    for record in sweep(REFERENCE, options):
        result.add(record)
    assert [r.classification.kind for r in result.records] == ["stationary"] * 3
    data = json.loads(json.dumps(result.to_dict()))
    assert data["format"] == "bogie.sweep" and data["version"] == 1
    assert data["components"] == ["yt", "yw1"]
    record = data["records"][0]
    assert record["speed"] == 40.0 and record["direction"] == "up"
    assert set(record["sigma1"]) == {"yt", "yw1"}
    assert record["classification"]["kind"] == "stationary"
    assert record["period"] is None  # (a period only of periodic motion)
    assert len(record["final_state"]) == 14
    assert record == record_to_dict(result.records[0], ("yt", "yw1"))
    assert result.ranges("up") == [(40.0, 50.0, "stationary")]
    again = SweepResult.from_dict(data)
    assert again.to_dict() == data
    with pytest.raises(InputError, match=r"bogie\.sweep version 1"):
        SweepResult.from_dict({**data, "version": 99})
    assert result.to_csv().splitlines()[0] == (
        "direction,speed,section,yt,yw1,classification,refined"
    )
    assert record["refined"] is False


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((100.0, 110.0, 0.0), "dv"),
        ((100.0, 110.0, -1.0), "dv"),
        ((110.0, 100.0, 1.0), "dv"),
        ((0.0, 10.0, 1.0), "v_start"),
        ((100.0, float("inf"), 1.0), "finite"),
        ((1.0, 1000.0, 0.005), "at most"),
    ],
)
def test_bad_speed_grids_are_refused(args: tuple, match: str) -> None:
    with pytest.raises(ValidationError, match=match):
        SweepOptions(v_start=args[0], v_end=args[1], dv=args[2])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(direction="sideways"), "direction"),
        (dict(keep=("yt", "nope")), "keep"),
        (dict(record=0.0), "record"),
        (dict(transient=-1.0), "transient"),
    ],
)
def test_bad_sweep_settings_are_refused(kwargs: dict, match: str) -> None:
    with pytest.raises(ValidationError, match=match):
        SweepOptions(v_start=100.0, v_end=101.0, dv=1.0, **kwargs)


def test_a_bad_worker_count_or_start_state_is_refused() -> None:
    options = SweepOptions(v_start=100.0, v_end=101.0, dv=1.0)
    with pytest.raises(InputError, match="workers"):
        list(sweep(REFERENCE, options, workers=0))
    with pytest.raises(InputError, match="y0"):
        list(sweep(REFERENCE, options, np.zeros(3)))


def test_downward_grid() -> None:
    assert speed_grid(130.0, 120.0, -2.5).tolist() == [130.0, 127.5, 125.0, 122.5, 120.0]
    assert speed_grid(60.0, 130.0, 0.1).size == 701


def test_serial_executor_is_the_default() -> None:
    spec = breaker_spec(transient=5.0, record=10.0)
    assert _same(
        list(sweep_values(spec, [-0.4], "up")),
        list(sweep_values(spec, [-0.4], "up", executor=SerialExecutor())),
    )


def test_resultant_diagram_has_a_panel_per_direction_and_the_overlay() -> None:
    from bogie.studies.figures import resultant_diagram, to_html

    result = SweepResult(REFERENCE)
    options = SweepOptions(
        v_start=95.0,
        v_end=97.0,
        dv=1.0,
        direction="both",
        transient=1.0,
        record=2.0,
        disturbance={"yw1": 0.012},
    )
    for record in sweep(REFERENCE, options):
        result.add(record)
    figure = resultant_diagram(result)
    names = [trace.name for trace in figure.data]
    assert {"up: Σ1", "up: R(Σ2)", "down: Σ1", "down: R(Σ2)"} <= set(names)
    up_sigma2 = next(t for t in figure.data if t.name == "up: R(Σ2)")
    # The R-image: -yt of the Sigma2 points, in mm.
    expected = -np.concatenate([r.section2[:, 0] for r in result.direction("up")]) * 1e3
    assert np.allclose(up_sigma2.y, expected)
    assert to_html(figure, "t").count("<title>t</title>") == 1
    with pytest.raises(ValueError, match="kept"):
        resultant_diagram(result, "pht")


def test_refinement_locates_the_symmetry_breaking_to_the_width() -> None:
    spec = breaker_spec(warm_start=False)
    grid = list(sweep_values(spec, [-0.3, -0.1, 0.1, 0.3], "up"))
    refined = list(refine_transitions(spec, grid, 1e-3))
    assert refined and all(r.refined and r.direction == "up" for r in refined)
    result = SweepResult(REFERENCE, components=("x", "z"))
    for record in grid + refined:
        result.add(record)
    [transition] = result.transitions()["up"]
    assert transition.label == "symmetry breaking"
    assert transition.after - transition.before <= 1e-3
    # A little below 0: near the pitchfork a cold start's z decays slowly, and the small z,
    # measured at its own amplitude, shows its asymmetry.
    assert -0.02 < transition.before < transition.after < 0.01
    values = [r.value for r in result.direction("up")]
    assert values == sorted(values)  # the refined points between the grid's, in path order
    # The same records, in the same order, from two worker processes.
    with ProcessExecutor(2) as executor:
        parallel = list(refine_transitions(spec, grid, 1e-3, executor=executor))
    assert [r.value for r in parallel] == [r.value for r in refined]
    assert all(
        np.array_equal(a.section1, b.section1) for a, b in zip(parallel, refined, strict=True)
    )


def test_refinement_width_is_validated() -> None:
    with pytest.raises(InputError, match="float resolution of values near 130"):
        refinement_width([60.0, 130.0], 1e-15)
    with pytest.raises(InputError, match="refine must be finite"):
        refinement_width([60.0, 130.0], float("nan"))
    assert refinement_width([60.0, 130.0], 1e-6) == 1e-6


def test_a_long_period_is_found_from_a_recording_extended_for_it() -> None:
    # Two free oscillators with frequencies 1 and 1/24: on v = 0 the sequence of (x, u)
    # repeats after 24 crossings. Recorded for 20 of them, it is not periodic within 16;
    # asked for periods up to 32, the sweep records on until it can tell: 24/24.
    M = np.zeros((4, 4))
    M[0, 1], M[1, 0], M[2, 3], M[3, 2] = 1.0, -1.0, 1 / 24, -1 / 24
    spec = SweepSpec(
        system=linear_system(4),
        base_vector=M.ravel(),
        parameter_index=0,
        disturbance=np.array([1.0, 0.0, 1.0, 0.0]),
        transient=0.0,
        record=20 * 2 * math.pi,
        section=Section.zero_of(4, 1, side_index=0),
        keep=(0, 2),
        integrator={"rtol": 1e-11, "atol": 1e-13},
    )
    [default] = sweep_values(spec, [0.0], "up")
    assert default.classification.kind == "irregular"
    [long] = sweep_values(replace(spec, classify=ClassifyOptions(max_period=32)), [0.0], "up")
    # (Asymmetric: R(Sigma2) meets the slow oscillator half a fast period later, at odd
    # multiples of pi/24 where Sigma1 meets it at even ones.)
    assert long.classification.label == "periodic 24/24, asymmetric"
    assert len(long.section1) >= 72  # three periods were recorded


def test_a_seam_on_another_attractor_is_recomputed_from_the_true_path() -> None:
    # Warm from z = 0.01 on the symmetric side, the true path carries z ~ 1e-34 over the
    # pitchfork and stays symmetric for hundreds of time units; the second chunk starts cold
    # at -0.1 from z = 0.01, keeps z ~ 1e-11 and leaves the symmetric cycle at 0.2. Its
    # residual z is no match for the true one, so its every record is recomputed: the records
    # are the sequential ones, bit for bit.
    spec = breaker_spec(transient=200.0, record=40.0)
    mus = [-0.3, -0.2, -0.1, 0.1, 0.2]
    sequential = list(sweep_values(spec, mus, "up"))
    chunked = list(sweep_values(spec, mus, "up", chunks_per_direction=2, warmup=1))
    assert [r.classification.symmetric for r in sequential] == [True] * 5
    assert _same(sequential, chunked)
    assert [(r.chunk, r.recomputed) for r in chunked] == [(0, False)] * 2 + [(1, True)] * 3
    # The speculative chunk alone did reach the asymmetric cycles.
    from bogie.dynamics.sweep import follow

    guessed = list(follow(spec, [-0.2, -0.1, 0.1, 0.2], "up", record_from=1))
    assert guessed[-1].classification.symmetric is False


def test_a_seam_on_the_same_attractor_rejoins_at_its_first_value() -> None:
    # From z = 0 the motion stays on the symmetric subspace (z exactly 0): one cycle per value.
    spec = breaker_spec(transient=100.0, record=30.0, disturbance=np.array([1.0, 0.0, 0.0]))
    mus = [-0.4, -0.35, -0.3, -0.25, -0.2, -0.15]
    sequential = list(sweep_values(spec, mus, "up"))
    chunked = list(sweep_values(spec, mus, "up", chunks_per_direction=3, warmup=1))
    assert [(r.chunk, r.recomputed) for r in chunked] == [
        (0, False),
        (0, False),
        (1, True),
        (1, False),
        (2, True),
        (2, False),
    ]
    for a, b in zip(sequential, chunked, strict=True):
        assert a.classification.label == b.classification.label
        assert seam_distance(a, b) <= SEAM_TOLERANCE
    # The first seam's record is the true path's own: computed from its state, bit for bit.
    assert np.array_equal(sequential[2].section1, chunked[2].section1)


def test_seam_distance_tells_motions_apart() -> None:
    spec = breaker_spec(transient=100.0, record=30.0, disturbance=np.array([1.0, 0.0, 0.0]))
    [symmetric] = sweep_values(spec, [-0.2], "up")
    [again] = sweep_values(replace(spec, disturbance=symmetric.carried_state), [-0.2], "up")
    assert seam_distance(symmetric, again) <= SEAM_TOLERANCE
    assert seam_distance(symmetric, symmetric) == 0.0
    [asymmetric] = sweep_values(breaker_spec(transient=100.0, record=30.0), [0.2], "up")
    assert asymmetric.classification.symmetric is False
    mirror = replace(asymmetric, section1=asymmetric.section2, section2=asymmetric.section1)
    assert seam_distance(asymmetric, mirror) > 0.1  # the other branch of the pitchfork
    residual = replace(
        again,
        section1=np.add(again.section1, [0.0, 1e-6]),
        amplitudes=np.add(again.amplitudes, [0.0, 1e-6]),
    )  # z moves in one
    assert seam_distance(again, residual) >= 1.0
    failed = replace(again, status="step_too_small")
    assert seam_distance(symmetric, failed) == math.inf
    irregular = replace(again, classification=replace(again.classification, kind="irregular"))
    assert seam_distance(irregular, irregular) == math.inf  # chaos never matches


def test_the_carried_state_is_the_last_sigma1_crossing() -> None:
    [record] = sweep_values(breaker_spec(transient=50.0, record=20.0), [-0.3], "up")
    assert record.carried_state is not None
    assert record.carried_state[1] == pytest.approx(0.0, abs=1e-12)  # on the section y = 0
    assert np.array_equal(record.carried_state[[0, 2]], record.section1[-1])
    assert not np.array_equal(record.carried_state, record.final_state)


def test_where_the_previous_value_stopped_on_the_cycle_does_not_change_the_next() -> None:
    # Started from two points of one hunting cycle (a tenth of a second apart), the sweep
    # hands both on at the same phase: the next speeds' records agree to the integration error.
    from bogie.dynamics import integrate
    from bogie.dynamics.sweep import follow
    from bogie.studies.sweep import bogie_sweep_spec

    options = SweepOptions(v_start=95.0, v_end=96.0, dv=0.5, disturbance={"yw1": 0.012})
    spec = bogie_sweep_spec(REFERENCE, options)
    [settled] = follow(spec, [95.0], "up")
    later = integrate(
        spec.system, spec.vector(95.0), settled.final_state, 0.1, **spec.integrator
    ).y_final
    one = list(follow(spec, [95.0, 95.5, 96.0], "up", start=settled.final_state))
    two = list(follow(spec, [95.0, 95.5, 96.0], "up", start=later))
    for a, b in zip(one[1:], two[1:], strict=True):
        assert a.classification.label == b.classification.label == "periodic 1/1, symmetric"
        assert seam_distance(a, b) < 1e-9
        assert np.allclose(a.carried_state, b.carried_state, rtol=1e-7, atol=1e-12)


def test_the_document_says_where_the_chunks_began_and_what_was_recomputed() -> None:
    spec = breaker_spec(transient=200.0, record=40.0)
    records = list(
        sweep_values(spec, [-0.3, -0.2, -0.1, 0.1, 0.2], "up", chunks_per_direction=2, warmup=1)
    )
    result = SweepResult(REFERENCE, components=("x", "z"), records=records)
    data = json.loads(json.dumps(result.to_dict()))
    assert data["chunks"] == [
        {
            "direction": "up",
            "chunk": 0,
            "first_index": 0,
            "first_speed": -0.3,
            "speeds": 2,
            "recomputed": 0,
        },
        {
            "direction": "up",
            "chunk": 1,
            "first_index": 2,
            "first_speed": -0.1,
            "speeds": 3,
            "recomputed": 3,
        },
    ]
    again = SweepResult.from_dict(data)
    assert [(r.chunk, r.recomputed) for r in again.records] == [
        (r.chunk, r.recomputed) for r in records
    ]
    assert np.array_equal(again.records[-1].carried_state, records[-1].carried_state)
    assert again.to_dict() == data
