"""Calibration: the values of unknown parameters for which the model's bifurcation values match
given ones (published for a vehicle, or measured on one).

A target fixes one of these quantities:

    hopf_speed      the linear critical speed V_A [m/s]: the Hopf point of the zero solution
    hopf_frequency  the frequency of the oscillation born there [Hz]
    fold_speed      the nonlinear critical speed V_C [m/s]: the fold of cycles

There are as many unknowns as targets. With one, a bracketing search (the Illinois variant of
regula falsi) runs inside its bounds, which must bracket the target. With several, Newton's
method runs from the preset's values, with a forward-difference Jacobian and steps clipped to
the bounds and halved until the residual shrinks. Every model evaluation is yielded as it is
made (a fold costs a continuation, some 7 s); the last one, marked ``converged``, is the answer.
Residuals are relative: (quantity - target) / target.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from bogie.errors import ConvergenceError, InputError
from bogie.model.params import PARAMETER_NAMES, BogieParams
from bogie.studies.continuation import fold_of_cycles
from bogie.studies.stationary import hopf_point

QUANTITIES = {
    "hopf_speed": "m/s",
    "hopf_frequency": "Hz",
    "fold_speed": "m/s",
}


@dataclass(frozen=True)
class Unknown:
    """A parameter to find, between ``low`` and ``high`` (its units: BogieParams.units())."""

    name: str
    low: float
    high: float

    def __post_init__(self) -> None:
        if self.name not in PARAMETER_NAMES:
            raise InputError(
                f"unknown parameter {self.name!r}; known: {', '.join(PARAMETER_NAMES)}"
            )
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise InputError(
                f"the bounds of {self.name} must be finite with low < high; got "
                f"[{self.low}, {self.high}]"
            )


@dataclass(frozen=True)
class Target:
    """A value the model must reproduce."""

    quantity: str
    value: float

    def __post_init__(self) -> None:
        if self.quantity not in QUANTITIES:
            raise InputError(f"unknown quantity {self.quantity!r}; known: {', '.join(QUANTITIES)}")
        if not (math.isfinite(self.value) and self.value > 0):
            raise InputError(f"the target {self.quantity} must be finite and > 0; got {self.value}")


@dataclass(frozen=True)
class Evaluation:
    """One run of the model: the unknowns' values, the quantities there, the residuals."""

    values: dict[str, float]
    quantities: dict[str, float]
    residuals: dict[str, float]
    purpose: str  # "bracket", "step" or "jacobian"
    converged: bool = False

    @property
    def error(self) -> float:
        """The largest relative residual."""
        return max(abs(r) for r in self.residuals.values())

    def as_dict(self) -> dict[str, Any]:
        return {"values": self.values, "quantities": self.quantities,
                "residuals": self.residuals, "purpose": self.purpose,
                "converged": self.converged}  # fmt: skip


def model_quantities(
    params: BogieParams, quantities: Sequence[str], v_min: float, v_max: float
) -> dict[str, float]:
    """The bifurcation values ``quantities`` of the model with ``params``."""
    hopf = hopf_point(params, v_min, v_max)
    found = {"hopf_speed": hopf.value, "hopf_frequency": hopf.frequency_hz}
    if "fold_speed" in quantities:
        found["fold_speed"] = fold_of_cycles(params, v_min=v_min, v_max=v_max, hopf=hopf).value
    return {name: found[name] for name in quantities}


def calibrate(
    params: BogieParams,
    unknowns: Sequence[Unknown],
    targets: Sequence[Target],
    *,
    v_min: float = 40.0,
    v_max: float = 140.0,
    rtol: float = 1e-7,
    max_evaluations: int = 40,
) -> Iterator[Evaluation]:
    """Find the ``unknowns`` for which the model with ``params`` (the other parameters)
    reproduces the ``targets`` to the relative tolerance ``rtol``, searching the speeds
    ``[v_min, v_max]``. Yields every evaluation; the last is the answer (``converged``).
    Raises ConvergenceError when the bounds do not bracket a single target or the search
    stalls, after the evaluations it made."""
    if not isinstance(params, BogieParams):
        raise InputError(f"params must be BogieParams; got {type(params).__name__}")
    if not unknowns or len(unknowns) != len(targets):
        raise InputError(
            f"there must be as many unknowns as targets, at least one; got {len(unknowns)} "
            f"unknowns and {len(targets)} targets"
        )
    names = [u.name for u in unknowns]
    quantities = [t.quantity for t in targets]
    for what, listed in (("unknowns", names), ("targets", quantities)):
        if len(set(listed)) != len(listed):
            raise InputError(f"the {what} must differ; got {listed}")
    if not 0 < rtol < 1:
        raise InputError(f"rtol must be in (0, 1); got {rtol}")

    def evaluate(x: Sequence[float], purpose: str) -> Evaluation:
        values = {name: float(v) for name, v in zip(names, x, strict=True)}
        found = model_quantities(params.replace(**values), quantities, v_min, v_max)
        residuals = {t.quantity: (found[t.quantity] - t.value) / t.value for t in targets}
        return Evaluation(values, found, residuals, purpose)

    search = _bracket if len(unknowns) == 1 else _newton
    yield from search(evaluate, unknowns, targets, params, rtol, max_evaluations)


def _bracket(evaluate: Any, unknowns: Sequence[Unknown], targets: Sequence[Target],
             params: BogieParams, rtol: float, budget: int) -> Iterator[Evaluation]:  # fmt: skip
    """Illinois regula falsi on the one unknown's bounds."""
    unknown, target = unknowns[0], targets[0]
    a, b = unknown.low, unknown.high
    first, second = evaluate([a], "bracket"), evaluate([b], "bracket")
    for end in (first, second):
        if end.error <= rtol:
            yield replace(end, converged=True)
            return
    yield first
    yield second
    fa, fb = first.residuals[target.quantity], second.residuals[target.quantity]
    if fa * fb > 0:
        raise ConvergenceError(
            f"[{a}, {b}] does not bracket {target.quantity} = {target.value}: it is "
            f"{first.quantities[target.quantity]:.6g} at {unknown.name} = {a} and "
            f"{second.quantities[target.quantity]:.6g} at {b}"
        )
    for _ in range(budget - 2):
        c = (a * fb - b * fa) / (fb - fa)
        current = evaluate([c], "step")
        fc = current.residuals[target.quantity]
        if abs(fc) <= rtol or abs(b - a) <= 4 * np.finfo(float).eps * max(abs(a), abs(b)):
            yield replace(current, converged=True)
            return
        yield current
        if fc * fb < 0:
            a, fa = b, fb  # the bracket is now [b, c]
        else:
            fa /= 2  # Illinois: the end kept twice loses half its weight
        b, fb = c, fc
    raise ConvergenceError(f"no convergence to rtol {rtol} in {budget} evaluations")


def _newton(evaluate: Any, unknowns: Sequence[Unknown], targets: Sequence[Target],
            params: BogieParams, rtol: float, budget: int) -> Iterator[Evaluation]:  # fmt: skip
    """Newton's method with a forward-difference Jacobian, steps clipped to the bounds."""
    low = np.array([u.low for u in unknowns])
    high = np.array([u.high for u in unknowns])
    start = np.array([getattr(params, u.name) for u in unknowns], dtype=float)
    x = np.where((start >= low) & (start <= high), start, 0.5 * (low + high))
    keys = [t.quantity for t in targets]
    residual = lambda e: np.array([e.residuals[k] for k in keys])  # noqa: E731
    current = evaluate(x, "step")
    used = 1
    while True:
        if current.error <= rtol:
            yield replace(current, converged=True)
            return
        yield current
        h = 1e-6 * (high - low)
        columns = []
        for j in range(x.size):
            if used >= budget:
                raise ConvergenceError(f"no convergence to rtol {rtol} in {budget} evaluations")
            shifted = evaluate(x + h[j] * np.eye(x.size)[j], "jacobian")
            used += 1
            yield shifted
            columns.append((residual(shifted) - residual(current)) / h[j])
        jacobian = np.stack(columns, axis=1)
        try:
            step = np.linalg.solve(jacobian, -residual(current))
        except np.linalg.LinAlgError:
            raise ConvergenceError(
                f"the targets do not determine the unknowns here (singular Jacobian at "
                f"{current.values})"
            ) from None
        scale = 1.0
        while True:
            if used >= budget:
                raise ConvergenceError(f"no convergence to rtol {rtol} in {budget} evaluations")
            trial = evaluate(np.clip(x + scale * step, low, high), "step")
            used += 1
            if np.linalg.norm(residual(trial)) < np.linalg.norm(residual(current)):
                break
            yield trial
            scale /= 2
            if scale < 1e-3:
                raise ConvergenceError(f"the search stalled at {current.values}")
        x = np.array([trial.values[u.name] for u in unknowns])
        current = trial
