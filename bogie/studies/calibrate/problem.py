"""One evaluation of a calibration: the residuals of the targets and the prior at the scaled
unknowns (:class:`Problem`, which pickles to run in worker processes; :func:`evaluate`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bogie.model.params import BogieParams
from bogie.studies.calibrate.measure import model_quantities, motion_quantities
from bogie.studies.calibrate.quantities import (
    ASYMMETRIC_WINDOW,
    CRITICALITY_MARGIN,
    KIND_MARGIN,
    SYMMETRY_MARGIN,
    TYPE_MARGIN,
    Target,
)
from bogie.studies.calibrate.unknown import Unknown
from bogie.studies.motion_targets import (
    ATTRACTOR,
    LYAPUNOV,
    LYAPUNOV_FLOOR,
    MOTION_QUANTITIES,
    AttractorClass,
)

# A motion target a search did not compute (its candidate too far from the other targets)
# counts this times its weight: more than any computed attractor target's miss (at most 1).
SKIPPED_RESIDUAL = 2.0


@dataclass(frozen=True)
class Problem:
    """Everything an evaluation needs (it pickles, to run in worker processes)."""

    params: BogieParams
    unknowns: tuple[Unknown, ...]
    targets: tuple[Target, ...]
    v_min: float
    v_max: float
    prior: float
    u_base: tuple[float, ...]

    def values(self, u: Sequence[float] | NDArray[np.float64]) -> dict[str, float]:
        return {k.name: k.from_u(float(v)) for k, v in zip(self.unknowns, u, strict=True)}

    def residuals(
        self, found: Mapping[str, Any], u: Sequence[float] | NDArray[np.float64]
    ) -> list[float]:
        """The targets' residuals, then the prior's."""
        out = [self.residual(target, found) for target in self.targets]
        if self.prior:
            out += [self.prior * (float(v) - b) for v, b in zip(u, self.u_base, strict=True)]
        return out

    def residual(self, target: Target, found: Mapping[str, Any]) -> float:
        """One target's residual (the package's docstring)."""
        weight = target.weight
        if found.get(f"{target.key}_skipped"):  # (a search's candidate far from the rest)
            return weight * SKIPPED_RESIDUAL
        if target.quantity in ("hopf_type", "branch_point_criticality"):
            side = 1.0 if target.value == "supercritical" else -1.0
            if target.quantity == "hopf_type":
                lead, margin = side * found["hopf_cycle_offset"] / found["hopf_speed"], TYPE_MARGIN
            else:
                lead, margin = side * found["branch_point_curvature"], CRITICALITY_MARGIN
            return weight * max(0.0, margin - lead) / margin
        if target.quantity == SYMMETRY_MARGIN:
            value = float(target.value)
            return weight * max(0.0, value - found[target.key]) / value
        if target.quantity == ASYMMETRIC_WINDOW:
            value = float(target.value)
            return weight * max(0.0, found[target.key] - value) / value
        if target.quantity == "branch_point_kind":
            lead = found["branch_point_kind_lead"]
            return weight * max(0.0, KIND_MARGIN - lead) / KIND_MARGIN
        if target.quantity == ATTRACTOR:
            asked = AttractorClass.parse(target.value)
            return weight * asked.mismatch(AttractorClass.parse(found[target.key]))
        if target.quantity == LYAPUNOV:
            tolerance = max(found[f"{target.key}_spread"], LYAPUNOV_FLOOR)
            return weight * (found[target.key] - float(target.value)) / tolerance
        value = float(target.value)
        return weight * (found[target.key] - value) / value


def evaluate(problem: Problem, u: NDArray[np.float64]) -> tuple[list[float], dict[str, Any]]:
    """The residuals at the scaled unknowns ``u`` and the payload kept of the evaluation."""
    return evaluate_staged(problem, None, u)


def evaluate_staged(
    problem: Problem, stage: float | None, u: NDArray[np.float64]
) -> tuple[list[float], dict[str, Any]]:
    """As :func:`evaluate`, but the motion targets (the costly ones) are computed only where
    the other targets' cost (their squared residuals summed) is at most ``stage`` (None:
    always); elsewhere each is ``<key>_skipped`` and its residual SKIPPED_RESIDUAL times its
    weight, so that a search ranks the candidates near the rest first."""
    values = problem.values(u)
    params = problem.params.replace(**values)
    motion = [t for t in problem.targets if t.quantity in MOTION_QUANTITIES]
    others = [t for t in problem.targets if t.quantity not in MOTION_QUANTITIES]
    found = model_quantities(params, others, problem.v_min, problem.v_max) if others else {}
    if (
        motion
        and stage is not None
        and sum(problem.residual(t, found) ** 2 for t in others) > stage
    ):
        found.update({f"{t.key}_skipped": True for t in motion})
    else:
        found.update(motion_quantities(params, motion, problem.v_min))
    return problem.residuals(found, u), {"values": values, "quantities": found}
