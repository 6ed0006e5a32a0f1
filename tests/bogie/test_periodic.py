"""Periodic orbits and their continuation on systems with known cycles, and the monodromy
matrix of the bogie across its flange kinks."""

from __future__ import annotations

import math

import numpy as np
import pytest

import bogie
from bogie.dynamics.events import FOLD
from bogie.dynamics.integration import integrate
from bogie.dynamics.orbits import OrbitSettings
from bogie.dynamics.periodic import continue_orbits, cycle_from_hopf
from bogie.dynamics.shooting import Shooting
from bogie.errors import InputError
from tests.bogie.systems import QUINTIC_HOPF

OMEGA = 2.0


def test_cycle_radius_period_and_multipliers_of_the_quintic_normal_form() -> None:
    # r' = mu r + r^3 - r^5: at mu = -0.09 the unstable cycle has r^2 = (1 - sqrt(0.64)) / 2.
    mu = -0.09
    r2 = (1 - math.sqrt(1 + 4 * mu)) / 2
    guess, period = cycle_from_hopf(QUINTIC_HOPF, [mu, OMEGA], [0.0, 0.0], 0.3)
    point = next(continue_orbits(QUINTIC_HOPF, [mu, OMEGA], 0, guess, period, mu))
    assert float(np.hypot(*point.state)) == pytest.approx(math.sqrt(r2), rel=1e-8)
    assert point.period == pytest.approx(2 * math.pi / OMEGA, rel=1e-9)
    # Radial multiplier exp(T dg/dr r) with g = mu + r^2 - r^4: d(r g)/dr - g = 2 r^2 - 4 r^4.
    expected = math.exp(point.period * (2 * r2 - 4 * r2 * r2))
    assert abs(point.multipliers[0]) == pytest.approx(expected, rel=1e-6)
    assert point.trivial_multiplier_error < 1e-7 and not point.stable
    # A circle about the origin is symmetric (R = -I half a period later): continued on the
    # half-period map, whose radial multiplier is the square root of the full one.
    assert point.symmetric and point.half_multipliers is not None
    assert abs(point.half_multipliers[0]) == pytest.approx(math.sqrt(expected), rel=1e-6)


def test_branch_from_the_hopf_point_folds_at_the_known_value() -> None:
    small, period = cycle_from_hopf(QUINTIC_HOPF, [0.0, OMEGA], [0.0, 0.0], 0.1)
    larger, _ = cycle_from_hopf(QUINTIC_HOPF, [0.0, OMEGA], [0.0, 0.0], 0.15)
    points = list(
        continue_orbits(
            QUINTIC_HOPF,
            [0.0, OMEGA],
            0,
            small,
            period,
            -0.0099,
            second=(larger, -0.0225),
            settings=OrbitSettings(ds=0.1, ds_max=0.3, max_points=80, mu_max=0.05),
        )
    )
    folds = [p for p in points if p.special is not None and p.special.kind == FOLD]
    assert len(folds) == 1
    fold = folds[0]
    assert fold.value == pytest.approx(-0.25, abs=1e-7)
    assert fold.special is not None and fold.special.refined and fold.special.turn == "minimum"
    assert fold.special.precision <= 1e-7
    assert not fold.special.stable_before and fold.special.stable_after
    assert float(np.hypot(*fold.state)) == pytest.approx(math.sqrt(0.5), abs=1e-3)
    before = [p for p in points if p.value > -0.24 and p is not fold]
    # Unstable small cycles before the fold, stable large ones after it.
    assert all(not p.stable for p in points[: points.index(fold)])
    assert all(p.stable for p in points[points.index(fold) + 1 :])
    assert before and points[-1].value > 0.0  # it ends past mu_max on the stable branch


def test_bogie_monodromy_matches_finite_differences_across_flange_contact() -> None:
    params = bogie.presets.get("reference")
    problem = Shooting(
        bogie.BOGIE, params.to_vector(1.0), 0, False, np.ones(16), rtol=1e-12, atol=1e-15
    )
    V = 95.0
    # A point of the hunting cycle (flange contact twice a period) and its period.
    settled = integrate(bogie.BOGIE, params.to_vector(V), bogie.state(yw1=0.012), 20.0, rtol=1e-10)
    x0, T = settled.y_final, 0.3
    assert settled.amplitudes[0] > params.eta  # the trajectory reaches the flange
    _, M = problem.map_with_derivative(x0, T, V)
    step = 1e-7
    columns = []
    for j in range(14):
        e = np.zeros(14)
        e[j] = step * max(1.0, abs(x0[j]) / 1e-3)
        columns.append((problem.flow(x0 + e, T, V) - problem.flow(x0 - e, T, V)) / (2 * e[j]))
    fd = np.array(columns).T
    assert np.allclose(M, fd, rtol=1e-4, atol=1e-4 * np.abs(M).max())
    # The multipliers agree to the finite-difference accuracy.
    a = np.sort_complex(np.linalg.eigvals(M))
    b = np.sort_complex(np.linalg.eigvals(fd))
    assert np.allclose(a, b, atol=1e-4 * np.abs(a).max())


def test_settings_are_validated() -> None:
    with pytest.raises(InputError, match="ds"):
        OrbitSettings(ds=0.0)
    with pytest.raises(InputError, match="mu_min"):
        OrbitSettings(mu_min=2.0, mu_max=1.0)


@pytest.mark.slow
def test_bogie_branch_from_hopf_folds_at_the_nonlinear_critical_speed() -> None:
    from bogie.studies.continuation import ContinuationOptions, periodic_branch_from_hopf

    params = bogie.presets.get("reference")
    points = []
    after_fold = 0
    for point in periodic_branch_from_hopf(params, ContinuationOptions(max_points=200)):
        points.append(point)
        folds = [p for p in points if p.special and p.special.kind == FOLD and p.value < 80.0]
        after_fold += bool(folds)
        if after_fold > 6:
            break
    fold = next(p for p in points if p.special and p.special.kind == FOLD and p.value < 80.0)
    # The lowest speed of hunting: the down sweep keeps the cycle to 76.9 m/s.
    assert 76.5 < fold.value < 77.3
    assert fold.amplitudes[0] > params.eta  # in flange contact
    # (At a fold the trivial multiplier is half of a double one: rounding splits it by ~1e-5.)
    assert all(p.trivial_multiplier_error < 1e-5 for p in points)
    # Past the fold the cycles are stable; a brute-force simulation from a perturbed orbit
    # point settles on the continued cycle (amplitude and period).
    stable = points[-1]
    assert stable.stable and stable.value > fold.value
    settled = bogie.simulate(params, stable.value, stable.state * 1.01, 40.0, sample_rate=0)
    final = bogie.simulate(params, stable.value, settled.y_final, 10.0, sample_rate=0)
    assert final.amplitudes[0] == pytest.approx(stable.amplitudes[0], rel=2e-3)
    sigma1 = final.crossings.on(1).t
    assert np.diff(sigma1).mean() == pytest.approx(stable.period, rel=1e-3)


def test_period_doubling_and_neimark_sacker_are_detected_where_known() -> None:
    from bogie.dynamics.events import NEIMARK_SACKER, PERIOD_DOUBLING
    from tests.bogie.systems import TWISTED

    omega = 0.3
    start = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    stops = []
    points = list(
        continue_orbits(
            TWISTED,
            [-0.31, omega],
            0,
            start,
            2 * math.pi,
            -0.31,
            second=(start, -0.26),
            state_scale=1.0,
            mu_scale=1.0,
            settings=OrbitSettings(ds=0.05, ds_max=0.05, max_points=40, mu_max=0.8),
            stop=lambda: bool(stops.append(1)) and len(stops) > 100,
        )
    )
    values = [p.value for p in points]
    assert values[-1] > 0.8 or len(points) == 40
    # The multiplier -exp(2 pi mu) of the twisted direction, checked at every point.
    for p in points:
        assert np.min(np.abs(p.multipliers + math.exp(2 * math.pi * p.value))) < 1e-6
    found = {p.special.kind: p for p in points if p.special}
    assert set(found) == {PERIOD_DOUBLING, NEIMARK_SACKER}
    assert found[PERIOD_DOUBLING].value == pytest.approx(0.0, abs=1e-7)
    assert found[NEIMARK_SACKER].value == pytest.approx(0.5, abs=1e-7)
    assert all(p.special.refined and p.special.precision <= 1e-7 for p in found.values())
    assert found[PERIOD_DOUBLING].special.stable_before
    assert not found[PERIOD_DOUBLING].special.stable_after


def test_closing_the_continuation_generator_or_a_stop_callback_ends_it() -> None:
    guess, period = cycle_from_hopf(QUINTIC_HOPF, [-0.09, OMEGA], [0.0, 0.0], 0.3)
    calls = []
    points = list(
        continue_orbits(
            QUINTIC_HOPF,
            [-0.09, OMEGA],
            0,
            guess,
            period,
            -0.09,
            stop=lambda: len(calls.append(1) or calls) > 2,
        )
    )
    assert len(points) == 3  # the first point, then two steps before stop() said so
    stream = continue_orbits(QUINTIC_HOPF, [-0.09, OMEGA], 0, guess, period, -0.09)
    next(stream)
    stream.close()
