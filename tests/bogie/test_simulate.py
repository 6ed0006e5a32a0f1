"""Bogie simulations: the reference case (V = 100 m/s), sections, results, misuse."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import bogie
from bogie import InputError, ParameterError, SimulationResult, presets, simulate, state
from bogie.model.reference import reference_rhs

REFERENCE = presets.get("reference")
Y0 = state(yw1=0.012)


@pytest.mark.slow
def test_spec_case_agrees_with_scipy_dop853_on_the_reference_rhs() -> None:
    # The reference case: V = 100 m/s from yw1 = 12 mm, 10 s; scipy at rtol 1e-12, atol 1e-15 on the
    # independent NumPy right-hand side. The motion is a periodic hunting cycle there.
    scipy_result = solve_ivp(
        lambda t, y: reference_rhs(y, 100.0, REFERENCE),
        (0.0, 10.0),
        Y0,
        method="DOP853",
        rtol=1e-12,
        atol=1e-15,
    )
    assert scipy_result.success
    expected = scipy_result.y[:, -1]
    for method in ("DOP853", "DOP5"):
        ours = simulate(
            REFERENCE, 100.0, Y0, 10.0, method=method, rtol=1e-11, atol=1e-14, sample_rate=0
        )
        assert ours.success
        relative = np.abs(ours.y_final - expected).max() / np.abs(expected).max()
        assert relative < 1e-6, (method, relative)


def test_spec_case_is_a_converged_hunting_motion() -> None:
    coarse = simulate(REFERENCE, 100.0, Y0, 10.0, rtol=1e-8, sample_rate=0)
    fine = simulate(REFERENCE, 100.0, Y0, 10.0, rtol=1e-12, atol=1e-14, sample_rate=0)
    scale = np.abs(fine.y_final).max()
    assert np.abs(coarse.y_final - fine.y_final).max() < 1e-5 * scale
    # Flange contact is reached every half cycle: the switching points are located.
    assert fine.stats.switches_located > 100


def test_crossings_lie_on_the_sections() -> None:
    result = simulate(REFERENCE, 100.0, Y0, 5.0, rtol=1e-10)
    crossings = result.crossings
    assert len(crossings) > 20
    dyt_scale = np.abs(result.y[:, 11]).max()
    assert np.abs(crossings.y[:, 11]).max() < 1e-7 * dyt_scale  # dyt = 0
    yt = crossings.y[:, 4]
    assert np.all(yt[crossings.section == 1] >= 0) and np.all(yt[crossings.section == 2] < 0)
    assert np.all(np.diff(crossings.t) > 0)
    # The dense-output crossings agree with the uniform samples around them.
    k = np.searchsorted(result.t, crossings.t)
    assert np.all(result.t[k - 1] <= crossings.t) and np.all(crossings.t <= result.t[k])


def test_stable_speed_decays_to_the_zero_solution() -> None:
    result = simulate(REFERENCE, 40.0, state(yw1=0.001), 20.0, sample_rate=10.0)
    assert result.success
    assert np.abs(result.y_final).max() < 1e-6


def test_result_serialises_to_json() -> None:
    result = simulate(REFERENCE, 100.0, Y0, 1.0, sample_rate=50.0)
    data = json.loads(json.dumps(result.to_dict()))
    assert data["format"] == "bogie.simulation" and data["version"] == 1
    assert data["state_names"][:2] == ["yw1", "yw2"]
    assert len(data["t"]) == 51 and len(data["y"][0]) == 14
    assert len(data["crossings"]["t"]) == len(result.crossings)
    assert data["params"] == REFERENCE.model_dump()
    assert data["stats"]["steps"] == result.stats.steps


def test_public_api_names() -> None:
    assert bogie.presets.get("reference") is REFERENCE
    assert "reference" in bogie.presets.names()
    assert bogie.rhs(Y0, 100.0, REFERENCE).shape == (14,)
    assert issubclass(bogie.ParameterError, bogie.BogieError)


@pytest.mark.parametrize(
    ("args", "error", "match"),
    [
        ((REFERENCE, 0.0, Y0, 1.0), InputError, "speed"),
        ((REFERENCE, -5.0, Y0, 1.0), InputError, "speed"),
        ((REFERENCE, math.inf, Y0, 1.0), InputError, "speed"),
        ((REFERENCE, 100.0, Y0, 0.0), InputError, "t_end"),
        ((REFERENCE, 100.0, Y0, -1.0), InputError, "t_end"),
        ((REFERENCE, 100.0, np.zeros(7), 1.0), InputError, "shape"),
        ((REFERENCE, 100.0, np.full(14, np.nan), 1.0), InputError, "finite"),
        (({"mw": 1.0}, 100.0, Y0, 1.0), InputError, "BogieParams"),
    ],
)
def test_misuse_raises(args: tuple, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        simulate(*args)


def test_bad_parameters_raise_before_integrating() -> None:
    with pytest.raises(ParameterError, match="mu"):
        simulate(REFERENCE.replace(mu=-0.1), 100.0, Y0, 1.0)


def test_numerical_failure_is_a_status() -> None:
    result = simulate(REFERENCE, 100.0, Y0, 10.0, max_steps=100)
    assert result.status == "max_steps" and not result.success
    assert "max_steps = 100" in result.message


def test_a_simulation_is_the_bogie_trajectory_with_its_settings() -> None:
    from dataclasses import fields

    from bogie.dynamics import Outcome, integrate
    from bogie.dynamics.analysis import AttractorRecord
    from bogie.dynamics.sweep import SweepRecord
    from bogie.studies.simulate import SECTIONS

    result = simulate(REFERENCE, 80.0, Y0, 0.5, sample_rate=100.0)
    trajectory = integrate(
        bogie.BOGIE, REFERENCE.to_vector(80.0), Y0, 0.5, sample_rate=100.0, section=SECTIONS
    )
    for field in fields(trajectory):
        mine, theirs = getattr(result, field.name), getattr(trajectory, field.name)
        if isinstance(mine, np.ndarray):
            assert np.array_equal(mine, theirs), field.name
        elif field.name != "crossings":
            assert mine == theirs, field.name
    assert np.array_equal(result.crossings.y, trajectory.crossings.y)
    assert (result.speed, result.rtol, result.atol) == (80.0, 1e-8, 1e-12)
    assert result.raise_for_status() is result
    # One declaration of status, message and stats, shared by every result.
    for kind in (bogie.dynamics.Trajectory, bogie.SimulationResult, AttractorRecord, SweepRecord):
        assert issubclass(kind, Outcome)
        assert [f.name for f in fields(kind)].count("status") == 1


def test_result_reads_back_from_json() -> None:
    result = simulate(REFERENCE, 100.0, Y0, 1.0, sample_rate=50.0)
    read = SimulationResult.from_dict(json.loads(json.dumps(result.to_dict())))
    for name in ("t", "y", "y_final", "amplitudes"):
        assert np.array_equal(getattr(read, name), getattr(result, name)), name
    for name in ("t", "y", "section"):
        assert np.array_equal(getattr(read.crossings, name), getattr(result.crossings, name))
    assert read.crossings.section.dtype == result.crossings.section.dtype
    assert read.y.shape == result.y.shape and read.crossings.y.shape == result.crossings.y.shape
    for name in (
        "t_final",
        "last_step",
        "method",
        "status",
        "message",
        "stats",
        "speed",
        "params",
        "rtol",
        "atol",
    ):
        assert getattr(read, name) == getattr(result, name), name
    assert read.to_dict() == result.to_dict()
    unsampled = simulate(REFERENCE, 100.0, Y0, 0.5, sample_rate=0)
    assert SimulationResult.from_dict(unsampled.to_dict()).y.shape == unsampled.y.shape
    with pytest.raises(InputError, match=r"not a bogie\.simulation"):
        SimulationResult.from_dict({"format": "bogie.sweep", "version": 1})
