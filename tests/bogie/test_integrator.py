"""The generic integrator against problems with known solutions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from bogie.dynamics import DOP5, DOP853, METHODS, Section, integrate
from bogie.dynamics.integration import integrate_many
from bogie.errors import InputError, IntegrationError
from tests.bogie.systems import BLOWUP, LORENZ, OSCILLATOR, SQRT, STOP, linear_system

W = np.array([2.0])  # oscillator angular frequency [rad/s]


def _oscillator_exact(t: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(W[0] * t), -W[0] * np.sin(W[0] * t)], axis=-1)


def _fixed_step_error(method: str, h: float, t_end: float = 2.0) -> tuple[float, float]:
    """Global error at t_end and worst dense-output error, with every step of size h."""
    result = integrate(
        OSCILLATOR,
        W,
        [1.0, 0.0],
        t_end,
        method=method,
        rtol=0.5,
        atol=1e3,
        first_step=h,
        max_step=h,
        sample_rate=1 / (0.37 * h),
    )
    assert result.stats.rejected_steps == 0
    final = np.abs(result.y_final - _oscillator_exact(np.array(t_end))).max()
    dense = np.abs(result.y - _oscillator_exact(result.t)).max()
    return float(final), float(dense)


@pytest.mark.parametrize(
    ("method", "order", "steps"),
    [("DOP5", 5, (0.1, 0.05, 0.025, 0.0125)), ("DOP853", 8, (0.4, 0.2, 0.1, 0.05))],
)
def test_convergence_order_with_fixed_steps(method: str, order: int, steps: tuple) -> None:
    errors = np.array([_fixed_step_error(method, h) for h in steps])
    # Least-squares slopes of log(error) against log(h): the end-point error oscillates with
    # the phase of the last step, a fit over four step sizes does not.
    final_slope = np.polyfit(np.log(steps), np.log(errors[:, 0]), 1)[0]
    assert order - 0.4 < final_slope < order + 0.4, final_slope
    # Dense output in between steps: local error O(h^(q+1)) with q = order - 1 here, so the
    # sampled trajectory converges at the full order too.
    dense_slope = np.polyfit(np.log(steps), np.log(errors[:, 1]), 1)[0]
    assert order - 0.4 < dense_slope < order + 0.4, dense_slope


@pytest.mark.parametrize("method", METHODS)
def test_error_follows_the_tolerance(method: str) -> None:
    t_end = 20.0
    errors = []
    for rtol in (1e-6, 1e-8, 1e-10):
        result = integrate(
            OSCILLATOR, W, [1.0, 0.0], t_end, method=method, rtol=rtol, atol=rtol * 1e-3
        )
        assert result.success
        errors.append(np.abs(result.y_final - _oscillator_exact(np.array(t_end))).max())
        # Global error of a tolerance-proportional method: a modest multiple of rtol here.
        assert errors[-1] < 100 * rtol * t_end
    assert errors[0] > errors[1] > errors[2]


@pytest.mark.parametrize("method", METHODS)
def test_linear_system_matches_matrix_exponential(method: str) -> None:
    rng = np.random.default_rng(7)
    n = 5
    M = rng.normal(size=(n, n)) - 1.5 * np.eye(n)
    y0 = rng.normal(size=n)
    result = integrate(
        linear_system(n),
        M.ravel(),
        y0,
        3.0,
        method=method,
        rtol=1e-11,
        atol=1e-14,
        sample_rate=10.0,
    )
    exact = np.array([expm(M * t) @ y0 for t in result.t])
    scale = np.abs(exact).max()
    assert np.abs(result.y - exact).max() < 1e-9 * scale
    assert np.allclose(result.y_final, expm(M * 3.0) @ y0, rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("method", METHODS)
def test_section_crossings_of_the_oscillator(method: str) -> None:
    # v = -w sin(w t) vanishes at t = k pi / w; x = cos(k pi) labels it: 1 where x >= 0.
    section = Section.zero_of(2, index=1, side_index=0)
    result = integrate(
        OSCILLATOR, W, [1.0, 0.0], 10.0, method=method, rtol=1e-11, atol=1e-14, section=section
    )
    k = np.arange(1, int(10.0 * W[0] / math.pi) + 1)
    assert len(result.crossings) == k.size
    assert np.abs(result.crossings.t - k * math.pi / W[0]).max() <= 1e-10
    assert list(result.crossings.section) == [1 if kk % 2 == 0 else 2 for kk in k]
    assert np.abs(result.crossings.y[:, 1]).max() < 1e-9
    assert np.allclose(result.crossings.y[:, 0], np.cos(k * math.pi), atol=1e-9)


def test_section_direction_filter() -> None:
    up = Section.zero_of(2, index=1, side_index=0, direction=1)
    result = integrate(OSCILLATOR, W, [1.0, 0.0], 10.0, rtol=1e-10, section=up)
    # v increases through 0 at the minima of x: t = (2k + 1) pi / w.
    expected = (2 * np.arange(result.crossings.t.size) + 1) * math.pi / W[0]
    assert result.crossings.t.size == 3
    assert np.abs(result.crossings.t - expected).max() < 1e-9
    assert set(result.crossings.section) == {2}


def _stop_exact(t_end: float, K: float) -> np.ndarray:
    """x = 2 sin t hits the stop x = 1 at t1 = pi/6, oscillates about K/(1+K) inside it,
    leaves at t2 and then moves freely again."""
    omega = math.sqrt(1.0 + K)
    x_eq = K / (1.0 + K)
    t1 = math.pi / 6.0
    v1 = 2.0 * math.cos(t1)
    amplitude = math.hypot(1.0 - x_eq, v1 / omega)
    phase = math.atan2(v1 / omega, 1.0 - x_eq)
    dwell = 2.0 * phase / omega  # x - x_eq = A cos(omega tau - phase) returns to 1 - x_eq
    t2 = t1 + dwell
    assert t_end > t2
    v2 = -amplitude * omega * math.sin(omega * dwell - phase)
    tau = t_end - t2
    return np.array([math.cos(tau) + v2 * math.sin(tau), -math.sin(tau) + v2 * math.cos(tau)])


def _stop_exact_at(t: float, K: float, a: float) -> np.ndarray:
    """(x, v) of STOP from (0, a), a > 1, at any time up to its return: x = a sin t until it
    reaches the stop x = 1 at t1, then x - x_eq = A cos(omega (t - t1) - phase), then free."""
    omega = math.sqrt(1.0 + K)
    x_eq = K / (1.0 + K)
    t1 = math.asin(1.0 / a)
    if t <= t1:
        return np.array([a * math.sin(t), a * math.cos(t)])
    v1 = a * math.cos(t1)
    amplitude = math.hypot(1.0 - x_eq, v1 / omega)
    phase = math.atan2(v1 / omega, 1.0 - x_eq)
    dwell = 2.0 * phase / omega
    tau = t - t1
    if tau <= dwell:
        angle = omega * tau - phase
        return np.array([x_eq + amplitude * math.cos(angle), -amplitude * omega * math.sin(angle)])
    v2 = -amplitude * omega * math.sin(omega * dwell - phase)
    tau -= dwell
    return np.array([math.cos(tau) + v2 * math.sin(tau), -math.sin(tau) + v2 * math.cos(tau)])


@pytest.mark.parametrize("method", METHODS)
def test_samples_are_accurate_in_the_steps_that_end_on_a_switching_point(method: str) -> None:
    # The dense output of a step is that of the piece it was taken on, also when the step ends
    # on a switching point (the new piece starts with the next step).
    K = 400.0
    result = integrate(
        STOP, [K], [0.0, 2.0], 3.0, method=method, rtol=1e-10, atol=1e-13, sample_rate=2000.0
    )
    exact = np.array([_stop_exact_at(t, K, 2.0) for t in result.t])
    assert np.abs(result.y - exact).max() < 1e-7


@pytest.mark.parametrize("method", METHODS)
def test_a_touch_inside_one_step_is_located(method: str) -> None:
    # From (0, 1 + 1e-7) the oscillator presses 1e-7 into the stop for about 1e-3 s, far less
    # than a step at this tolerance: seen from the slopes at the step ends, cut there.
    K, a = 400.0, 1.0 + 1e-7
    result = integrate(
        STOP, [K], [0.0, a], 3.0, method=method, rtol=1e-8, atol=1e-11, sample_rate=1000.0
    )
    assert result.stats.switches_located == 2
    assert np.abs(result.y_final - _stop_exact_at(3.0, K, a)).max() < 1e-8
    exact = np.array([_stop_exact_at(t, K, a) for t in result.t])
    assert np.abs(result.y - exact).max() < 1e-7  # dense output over steps of 0.5 s
    # Further away it does not touch: no switching point, and no extra work to speak of.
    clear = integrate(STOP, [K], [0.0, 1.0 - 1e-7], 3.0, method=method, rtol=1e-8, atol=1e-11)
    assert clear.stats.switches_located == 0


@pytest.mark.parametrize("method", METHODS)
def test_located_switching_points_keep_accuracy_at_a_kink(method: str) -> None:
    K = 400.0
    exact = _stop_exact(3.0, K)
    located = integrate(STOP, [K], [0.0, 2.0], 3.0, method=method, rtol=1e-10, atol=1e-13)
    plain = integrate(
        STOP, [K], [0.0, 2.0], 3.0, method=method, rtol=1e-10, atol=1e-13, locate_switches=False
    )
    assert located.stats.switches_located == 2
    assert plain.stats.switches_located == 0
    error_located = np.abs(located.y_final - exact).max()
    error_plain = np.abs(plain.y_final - exact).max()
    assert error_located < 1e-8
    assert error_located < error_plain
    # Cutting steps at the two kinks costs a few more evaluations, not many.
    assert located.stats.rhs_evaluations < 1.2 * plain.stats.rhs_evaluations


@pytest.mark.parametrize("method", METHODS)
def test_located_switching_points_make_the_error_follow_the_tolerance(method: str) -> None:
    # Tolerance proportionality: error / rtol stays bounded with location; without it the
    # step straddling each kink adds an error the controller does not see.
    exact = _stop_exact(3.0, 400.0)
    located_ratios, plain_ratios = [], []
    for rtol in (1e-6, 1e-8, 1e-10):
        kwargs = dict(method=method, rtol=rtol, atol=rtol * 1e-3)
        located = integrate(STOP, [400.0], [0.0, 2.0], 3.0, **kwargs)
        plain = integrate(STOP, [400.0], [0.0, 2.0], 3.0, locate_switches=False, **kwargs)
        located_ratios.append(np.abs(located.y_final - exact).max() / rtol)
        plain_ratios.append(np.abs(plain.y_final - exact).max() / rtol)
    assert max(located_ratios) < 10
    assert max(plain_ratios) > 10 * max(located_ratios)


def test_same_input_same_output_bit_for_bit() -> None:
    kwargs = dict(rtol=1e-9, sample_rate=50.0, section=Section.zero_of(3, 0, 2))
    a = integrate(LORENZ, [10.0, 28.0, 8 / 3], [1.0, 1.0, 1.0], 20.0, **kwargs)
    b = integrate(LORENZ, [10.0, 28.0, 8 / 3], [1.0, 1.0, 1.0], 20.0, **kwargs)
    assert a.y.tobytes() == b.y.tobytes()
    assert a.y_final.tobytes() == b.y_final.tobytes()
    assert a.crossings.t.tobytes() == b.crossings.t.tobytes()
    assert a.stats == b.stats


@pytest.mark.parametrize("method", METHODS)
def test_integrate_many_gives_each_row_what_integrate_gives_it_bit_for_bit(method: str) -> None:
    """Rows of the stop oscillator (switching points, section crossings on both sides), some
    pressing into the stop, some clear of it, each with its own first step: every row's end,
    crossings, peaks, last step and statistics are those of integrate() from that row, so no
    row depends on the others (their number, their order)."""
    rng = np.random.default_rng(3)
    states = rng.uniform(-2.0, 2.0, (9, 2))
    steps = np.array([0.0, 1e-3, 0.05, 0.0, 0.2, 1e-4, 0.0, 0.01, 0.5])
    kwargs = dict(method=method, rtol=1e-8, atol=1e-11, section=Section.zero_of(2, 1, 0))
    rows = integrate_many(STOP, [400.0], states, 2.5, first_steps=steps, **kwargs)
    assert sum(r.stats.switches_located for r in rows) > 0
    for state, step, row in zip(states, steps, rows, strict=True):
        one = integrate(STOP, [400.0], state, 2.5, first_step=step or None, **kwargs)
        assert row.y_final.tobytes() == one.y_final.tobytes()
        assert row.crossings.t.tobytes() == one.crossings.t.tobytes()
        assert row.crossings.y.tobytes() == one.crossings.y.tobytes()
        assert np.array_equal(row.crossings.section, one.crossings.section)
        assert row.amplitudes.tobytes() == one.amplitudes.tobytes()
        assert (row.last_step, row.stats, row.status) == (one.last_step, one.stats, one.status)
    alone = integrate_many(STOP, [400.0], states[4:5], 2.5, first_steps=steps[4:5], **kwargs)
    assert alone[0].y_final.tobytes() == rows[4].y_final.tobytes()


def test_integrate_many_reports_each_rows_failure_on_its_own() -> None:
    rows = integrate_many(BLOWUP, [], [[1.0], [-1.0], [0.5]], 2.0)
    one = integrate(BLOWUP, [], [1.0], 2.0)
    assert rows[0].status == one.status != "success"
    assert rows[0].message == one.message
    assert rows[1].status == "success"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(states=[[1.0, 0.0, 0.0]]), "shape"),
        (dict(states=[[1.0, math.inf]]), "finite"),
        (dict(first_steps=[-1.0]), "first_steps"),
        (dict(first_steps=[0.1, 0.1]), "first_steps"),
        (dict(sample_rate=10.0), "sample_rate"),
        (dict(t_end=0.0), "t_end"),
        (dict(bogus=1.0), "bogus"),
    ],
)
def test_integrate_many_misuse_raises_input_error(kwargs: dict, match: str) -> None:
    call = dict(states=[[1.0, 0.0]], t_end=1.0)
    call.update(kwargs)
    states, t_end = call.pop("states"), call.pop("t_end")
    with pytest.raises(InputError, match=match):
        integrate_many(OSCILLATOR, W, states, t_end, **call)


def test_samples_are_uniform_and_end_at_t_end() -> None:
    result = integrate(OSCILLATOR, W, [1.0, 0.0], 1.0, sample_rate=1000.0)
    assert result.t.size == 1001
    assert result.t[-1] == pytest.approx(1.0)
    assert np.allclose(np.diff(result.t), 1e-3)
    assert np.allclose(result.y[-1], result.y_final, atol=1e-12)
    assert result.y.shape == (1001, 2)


def test_statistics_count_the_work() -> None:
    result = integrate(OSCILLATOR, W, [1.0, 0.0], 5.0, method="DOP5")
    s = result.stats
    # DOP5 (FSAL): 6 new evaluations per attempt, 1 initial, 1 for the initial step guess.
    assert s.rhs_evaluations == 6 * (s.steps + s.rejected_steps) + 2
    assert result.method == "DOP5" and DOP5.stages == 6 and DOP853.stages == 12


def test_singular_solution_fails_with_a_status_not_a_hang() -> None:
    result = integrate(BLOWUP, [0.0], [1.0], 2.0)
    assert not result.success
    assert result.status in ("step_size_underflow", "non_finite")
    assert abs(result.t_final - 1.0) < 1e-6
    assert "t = 0.99" in result.message or "t = 1" in result.message
    with pytest.raises(IntegrationError):
        result.raise_for_status()


def test_non_finite_vector_field_is_reported() -> None:
    result = integrate(SQRT, [0.0], [1.0, 0.0], 3.0)
    assert result.status == "non_finite"
    assert result.t_final == pytest.approx(1.0, abs=1e-6)
    assert "non-finite" in result.message


def test_max_steps_stops_the_integration() -> None:
    result = integrate(LORENZ, [10.0, 28.0, 8 / 3], [1.0, 1.0, 1.0], 100.0, max_steps=50)
    assert result.status == "max_steps"
    assert 0.0 < result.t_final < 100.0
    assert "max_steps = 50" in result.message


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(y0=[1.0]), "shape"),
        (dict(y0=[1.0, math.nan]), "finite"),
        (dict(y0=[[1.0, 0.0]]), "shape"),
        (dict(t_end=0.0), "t_end"),
        (dict(t_end=-1.0), "t_end"),
        (dict(t_end=math.inf), "t_end"),
        (dict(rtol=0.0), "rtol"),
        (dict(rtol=2.0), "rtol"),
        (dict(atol=-1.0), "atol"),
        (dict(method="Euler"), "method"),
        (dict(sample_rate=0.0), "sample_rate"),
        (dict(max_steps=0), "max_steps"),
        (dict(p=np.zeros((1, 1))), "parameter"),
        (dict(sample_rate=1e9), "samples"),
    ],
)
def test_misuse_raises_input_error(kwargs: dict, match: str) -> None:
    call = dict(p=W, y0=[1.0, 0.0], t_end=1.0)
    call.update(kwargs)
    p, y0, t_end = call.pop("p"), call.pop("y0"), call.pop("t_end")
    with pytest.raises(InputError, match=match):
        integrate(OSCILLATOR, p, y0, t_end, **call)
