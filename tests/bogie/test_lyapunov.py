"""Lyapunov exponents against known answers."""

from __future__ import annotations

import numpy as np
import pytest

from bogie.dynamics.lyapunov import lyapunov_spectrum, maximal_exponent_two_trajectories
from bogie.errors import InputError
from tests.bogie.systems import LORENZ, OSCILLATOR, linear_system

LORENZ_P = [10.0, 28.0, 8.0 / 3.0]
LORENZ_Y0 = [1.0, 1.0, 20.0]
# Published exponents of the Lorenz system at the classical parameters (e.g. Sprott, Chaos and
# Time-Series Analysis, 2003: 0.9056, 0, -14.5723).
LORENZ_EXPONENTS = (0.9056, 0.0, -14.5723)


def test_linear_system_exponents_are_the_real_parts_of_the_eigenvalues() -> None:
    rng = np.random.default_rng(3)
    M = rng.normal(size=(4, 4)) - 2.0 * np.eye(4)  # a decaying state: nothing overflows
    expected = np.sort(np.linalg.eigvals(M).real)[::-1]
    result = lyapunov_spectrum(
        linear_system(4),
        M.ravel(),
        rng.normal(size=4),
        count=4,
        duration=400.0,
        rtol=1e-10,
        atol=1e-12,
    )
    # The estimate converges like log(const) / t.
    assert result.exponents == pytest.approx(expected, abs=0.01)
    # Liouville: the sum is the trace of M at every time, up to integration error.
    assert np.allclose(result.running.sum(axis=1), np.trace(M), atol=1e-7)


def test_lorenz_exponents_match_the_published_values() -> None:
    result = lyapunov_spectrum(
        LORENZ, LORENZ_P, LORENZ_Y0, count=3, duration=1000.0, transient=20.0, rtol=1e-9, atol=1e-12
    )
    l1, l2, l3 = result.exponents
    assert l1 == pytest.approx(LORENZ_EXPONENTS[0], rel=0.01)
    assert abs(l2) < 0.01
    assert l3 == pytest.approx(LORENZ_EXPONENTS[2], rel=0.01)
    assert result.running.shape == (2000, 3) and result.times[-1] == pytest.approx(1000.0)
    assert np.all(result.error < 0.05)


def test_sum_of_all_exponents_is_the_mean_divergence() -> None:
    # div f = -(sigma + 1 + beta) for Lorenz, constant along every trajectory.
    result = lyapunov_spectrum(
        LORENZ, LORENZ_P, LORENZ_Y0, count=3, duration=50.0, rtol=1e-10, atol=1e-12
    )
    assert result.exponents.sum() == pytest.approx(-(10.0 + 1.0 + 8.0 / 3.0), abs=1e-6)


def test_two_trajectory_method_agrees_on_the_chaotic_lorenz_attractor() -> None:
    spectrum = lyapunov_spectrum(
        LORENZ, LORENZ_P, LORENZ_Y0, count=1, duration=1000.0, transient=20.0, rtol=1e-9, atol=1e-12
    )
    two = maximal_exponent_two_trajectories(
        LORENZ, LORENZ_P, LORENZ_Y0, duration=1000.0, transient=20.0, rtol=1e-11, atol=1e-13
    )
    assert two.exponents[0] == pytest.approx(spectrum.exponents[0], rel=0.03)


def test_a_periodic_orbit_has_a_zero_exponent() -> None:
    result = lyapunov_spectrum(
        LORENZ,
        [10.0, 350.0, 8.0 / 3.0],
        LORENZ_Y0,
        count=2,
        duration=200.0,
        transient=50.0,
        rtol=1e-10,
        atol=1e-12,
    )
    assert abs(result.exponents[0]) < 0.02  # rho = 350: a stable periodic orbit


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(count=0), "count"),
        (dict(count=4), "count"),
        (dict(duration=0.0), "duration"),
        (dict(interval=-1.0), "interval"),
        (dict(interval=200.0), "exceed"),
        (dict(transient=float("nan")), "transient"),
    ],
)
def test_bad_settings(kwargs: dict, match: str) -> None:
    with pytest.raises(InputError, match=match):
        lyapunov_spectrum(LORENZ, LORENZ_P, LORENZ_Y0, **kwargs)


def test_a_system_without_variational_equations_is_refused() -> None:
    with pytest.raises(InputError, match="variational"):
        lyapunov_spectrum(OSCILLATOR, [1.0], [1.0, 0.0], duration=1.0)
