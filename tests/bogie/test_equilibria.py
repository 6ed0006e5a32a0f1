"""Equilibria, root locus and Hopf points against known answers."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

import bogie
from bogie.dynamics.equilibria import find_equilibrium, follow_equilibrium, locate_hopf
from bogie.errors import ConvergenceError, InputError
from bogie.studies.stationary import StationaryOptions, hopf_point, stationary_branch
from tests.bogie.systems import HOPF_NORMAL_FORM, LORENZ

REFERENCE = bogie.presets.get("reference")


@pytest.mark.parametrize("a", [-1.0, 1.0])  # supercritical and subcritical
def test_hopf_point_of_the_normal_form(a: float) -> None:
    hopf = locate_hopf(HOPF_NORMAL_FORM, [0.0, 2.5, a], 0, -0.7, 0.9, [0.1, 0.0])
    assert hopf.value == pytest.approx(0.0, abs=1e-9)
    assert hopf.frequency == pytest.approx(2.5, rel=1e-12)
    assert hopf.crossing_speed == pytest.approx(1.0, rel=1e-6)
    assert np.allclose(hopf.state, 0.0)


def test_root_locus_of_the_normal_form_is_mu_plus_i_omega() -> None:
    points = list(
        follow_equilibrium(
            HOPF_NORMAL_FORM, [0.0, 2.0, -1.0], 0, [-0.5, -0.25, 0.0, 0.25], [0.0, 0.0]
        )
    )
    assert [p.critical for p in points] == pytest.approx([-0.5 + 2j, -0.25 + 2j, 2j, 0.25 + 2j])
    assert [p.stable for p in points] == [True, True, False, False]


def test_newton_finds_the_nonzero_lorenz_equilibria() -> None:
    rho, beta = 28.0, 8.0 / 3.0
    x = find_equilibrium(LORENZ, [10.0, rho, beta], [8.0, 8.0, 25.0])
    c = np.sqrt(beta * (rho - 1))
    assert x == pytest.approx([c, c, rho - 1], rel=1e-12)


def test_lorenz_hopf_point_is_the_known_subcritical_one() -> None:
    # The nonzero equilibria of Lorenz lose stability at rho_H = sigma (sigma + beta + 3) /
    # (sigma - beta - 1) = 24.7368... (sigma = 10, beta = 8/3).
    sigma, beta = 10.0, 8.0 / 3.0
    rho_h = sigma * (sigma + beta + 3) / (sigma - beta - 1)
    guess = [np.sqrt(beta * 20), np.sqrt(beta * 20), 20.0]
    hopf = locate_hopf(LORENZ, [sigma, 21.0, beta], 1, 21.0, 30.0, guess)
    assert hopf.value == pytest.approx(rho_h, abs=1e-8)
    assert hopf.crossing_speed > 0


def test_bogie_hopf_point_agrees_with_a_direct_eigenvalue_computation() -> None:
    hopf = hopf_point(REFERENCE, StationaryOptions())
    # Directly: the eigenvalues of the Jacobian at 0 on both sides of the located speed.
    below = np.linalg.eigvals(bogie.jacobian(np.zeros(14), hopf.value - 1e-6, REFERENCE))
    above = np.linalg.eigvals(bogie.jacobian(np.zeros(14), hopf.value + 1e-6, REFERENCE))
    assert below.real.max() < 0 < above.real.max()
    at = np.linalg.eigvals(bogie.jacobian(np.zeros(14), hopf.value, REFERENCE))
    assert abs(at.real.max()) < 1e-6
    assert hopf.frequency == pytest.approx(abs(at[np.argmax(at.real)].imag), rel=1e-9)
    # The value of this implementation (saturated creep at the centred contact, docs/index.md).
    assert hopf.value == pytest.approx(84.93, abs=0.01)
    assert hopf.crossing_speed > 0


def test_stationary_branch_streams_and_stops() -> None:
    calls = []

    def stop() -> bool:
        calls.append(1)
        return len(calls) > 3

    points = list(stationary_branch(REFERENCE, 60.0, 120.0, 10.0, stop=stop))
    assert [p.value for p in points] == [60.0, 70.0, 80.0]
    assert all(p.stable for p in points)
    assert all(np.allclose(p.state, 0.0) for p in points)
    assert points[0].as_dict()["critical"][1] > 0


def test_no_crossing_and_bad_input() -> None:
    with pytest.raises(ConvergenceError, match="crosses"):
        hopf_point(REFERENCE, StationaryOptions(v_min=10.0, v_max=50.0))
    for v_min in (0.0, 0.5):  # below the studies' speed floor, 1 m/s
        with pytest.raises(ValidationError, match="v_min"):
            StationaryOptions(v_min=v_min, v_max=50.0)
    with pytest.raises(InputError):
        locate_hopf(HOPF_NORMAL_FORM, [0.0, 1.0, -1.0], 0, 1.0, -1.0, [0.0, 0.0])


@pytest.mark.parametrize(("a", "omega"), [(-1.0, 2.0), (1.0, 2.0), (-0.3, 5.0)])
def test_first_lyapunov_coefficient_of_the_normal_form(a: float, omega: float) -> None:
    from bogie.dynamics.equilibria import first_lyapunov_coefficient

    l1 = first_lyapunov_coefficient(HOPF_NORMAL_FORM, [0.0, omega, a], [0.0, 0.0])
    assert l1 == pytest.approx(2 * a / omega, rel=1e-6)


def test_bogie_hopf_point_is_supercritical_with_a_step_independent_coefficient() -> None:
    from bogie.dynamics.equilibria import first_lyapunov_coefficient
    from bogie.studies.stationary import hopf_type

    hopf = hopf_point(REFERENCE, StationaryOptions())
    found = hopf_type(REFERENCE, hopf)
    assert found.kind == "supercritical" and found.l1 is not None and found.l1 < 0
    assert found.cycle_slope > 0  # the small cycles lie above the Hopf point, as l1 says
    other = first_lyapunov_coefficient(
        bogie.BOGIE, REFERENCE.to_vector(hopf.value), hopf.state, step=1e-3
    )
    assert other == pytest.approx(found.l1, rel=0.01)


def test_without_spin_preload_the_hopf_point_is_the_linear_one_and_subcritical() -> None:
    # The centred contact carries no creep force, so the zero solution's Jacobian is the
    # linear-Kalker one (docs/model.md section 7: 92.64 m/s, 18.92 rad/s); the field is not
    # smooth there (creep forces ~ |F| F), so the type comes from where its small cycles lie:
    # below.
    from bogie.studies.stationary import hopf_type

    params = REFERENCE.replace(spin_preload=False)
    hopf = hopf_point(params, StationaryOptions())
    assert hopf.value == pytest.approx(92.635, abs=1e-3)
    assert hopf.frequency == pytest.approx(18.916, abs=1e-3)
    found = hopf_type(params, hopf)
    assert (found.kind, found.l1, found.test) == ("subcritical", None, "cycle direction")
    assert found.cycle_slope < 0
