"""The options are the signature: a study's public Python functions take their defaults from
the study's options model and from nowhere else, as the command line and the service do. A
parameter named as a field of the options has the field's default or none (none where the
field is required); one that stands for a field under another name is mapped in RENAMED, and
compared the same way; any other is named in NOT_OPTIONS, with what it is. A new study's
functions are listed in FUNCTIONS, or this fails."""

from __future__ import annotations

import inspect
import typing
from collections.abc import Callable
from typing import Any

import pytest

from bogie.studies import (
    analyze,
    attractors,
    basin,
    branches,
    calibrate,
    continuation,
    lyapunov,
    registry,
    simulate,
    stationary,
    sweep,
)
from bogie.studies import map as critical_map

# Each built-in study's public Python functions (by the study's name in the registry).
FUNCTIONS: dict[str, list[Callable[..., Any]]] = {
    "simulate": [simulate.simulate, simulate.simulation],
    "sweep": [sweep.sweep, sweep.bogie_sweep_spec],
    "analysis": [analyze.analyze],
    "lyapunov": [lyapunov.lyapunov_exponents],
    "stationary": [stationary.hopf_point, stationary.stationary_records],
    "continuation": [
        continuation.branch_tree,
        continuation.branch_start,
        continuation.branch_settings,
        continuation.start_from_hopf,
        continuation.periodic_branch_from_hopf,
        continuation.start_from_speed,
        continuation.periodic_branch_from_speed,
        continuation.fold_of_cycles,
        branches.tree_records,
    ],
    "calibration": [calibrate.calibrate, calibrate.model_quantities, calibrate.motion_quantities],
    "map": [critical_map.critical_speed_map, critical_map.map_point],
    "attractors": [attractors.attractor_map],
    "basin": [basin.basin_records],
}
# Parameters that stand for a field of the options under another name.
RENAMED = {"V": "speed"}  # (the speed of the physics, bogie.simulate's positional one)
# Parameters that are no field of the study's options: what a request cannot say.
NOT_OPTIONS = {
    "options": "the options themselves",
    "params": "the bogie, as BogieParams (the options hold the request's form of it)",
    "y0": "a full initial state, in place of the options' disturbance",
    "sections": "whether the Sigma1/Sigma2 crossings are located",
    "workers": "the worker processes a sweep starts when it is given no executor",
    "executor": "where the work runs",
    "classify": "an analysis' classification thresholds, as the engine's object",
    "hopf": "a Hopf point located already",
    "value": "one value of a map's parameter (its options give the grid of them)",
    "settings": "the continuation's settings made already (branch_settings)",
    "stop": "a function that stops the work when it says so",
    "system": "the vector field (the baseline's, to measure against)",
    "start": "the first point of a branch, started already",
    "transient": "the simulated time before a cycle is read off the attractor (from_speed)",
    "rtol": "a branch's integration tolerances (the continuation has no integrator options)",
    "atol": "a branch's integration tolerances (the continuation has no integrator options)",
    "baseline": "the method the current one replaced, to measure against",
    "step": "the finite differences' step of the calibration's least squares",
    "resume": "the records an earlier run of the same request stored",
}
CASES = [
    pytest.param(name, function, id=f"{name}:{function.__name__}")
    for name, functions in FUNCTIONS.items()
    for function in functions
]


def test_every_built_in_study_lists_its_functions() -> None:
    builtin = {
        name
        for name, study in registry.studies().items()
        if study.options.__module__.startswith("bogie.")
    }
    assert set(FUNCTIONS) == builtin


@pytest.mark.parametrize(("name", "function"), CASES)
def test_no_default_differs_from_the_options(name: str, function: Callable[..., Any]) -> None:
    options = registry.get(name).options
    fields = options.model_fields
    drifts = []
    for parameter in inspect.signature(function).parameters.values():
        if parameter.kind in (parameter.VAR_POSITIONAL, parameter.VAR_KEYWORD):
            continue  # (**settings: the options' fields, built into the options model)
        field = RENAMED.get(parameter.name, parameter.name)
        given = parameter.default
        if field in fields:
            info = fields[field]
            if given is parameter.empty:
                continue
            if info.is_required():
                drifts.append(f"{parameter.name}={given!r}, where {field} has no default")
            elif given != info.get_default(call_default_factory=True):
                expected = info.get_default(call_default_factory=True)
                drifts.append(f"{parameter.name}={given!r}, where {field} is {expected!r}")
        elif parameter.name not in NOT_OPTIONS:
            drifts.append(f"{parameter.name}: neither a field of {options.__name__} nor listed")
    assert not drifts, f"{function.__qualname__}: {'; '.join(drifts)}"


@pytest.mark.parametrize(("name", "function"), CASES)
def test_a_function_that_takes_options_takes_the_study_s(
    name: str, function: Callable[..., Any]
) -> None:
    hints = typing.get_type_hints(function)
    if "options" in hints:
        assert issubclass(registry.get(name).options, hints["options"])
