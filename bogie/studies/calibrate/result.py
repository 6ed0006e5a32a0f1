"""What a calibration streams and keeps: every :class:`Evaluation`, the answer
(:class:`Calibration`: the fit, its sensitivities and what it leaves unidentified), the
``bogie.calibration`` document and the evaluations as CSV."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bogie.dynamics.fitting import FitResult
from bogie.errors import InputError
from bogie.model.params import BogieParams
from bogie.studies.calibrate.problem import Problem
from bogie.studies.calibrate.quantities import (
    _CONSTRAINTS,
    ASYMMETRIC_WINDOW,
    QUANTITIES,
    SYMMETRY_MARGIN,
)
from bogie.studies.motion_targets import ATTRACTOR, LYAPUNOV, PATH_ENDS

FORMAT = "bogie.calibration"
FORMAT_VERSION = 2
# An unknown within this (of its scaled range) of a bound sits on it: the trust-region
# reflective method keeps its iterates strictly inside.
AT_BOUND = 1e-6
# Singular values below this fraction of the largest mark combinations not identified.
IDENTIFIED = 1e-3
# Targets whose residual is no relative error (no sensitivity d ln q / d ln p is read of them).
_NOT_RELATIVE = (*_CONSTRAINTS, SYMMETRY_MARGIN, ASYMMETRIC_WINDOW, ATTRACTOR, LYAPUNOV)


@dataclass(frozen=True)
class Evaluation:
    """One run of the model, as streamed: the unknowns' values, the quantities there, the
    targets' residuals (None where the model could not be evaluated: ``failure`` says why)."""

    index: int
    purpose: str  # "start", "step", "jacobian" or "sensitivity"
    u: tuple[float, ...]
    values: dict[str, float]
    quantities: dict[str, Any]
    residuals: dict[str, float] | None
    vector: tuple[float, ...]  # what the optimiser saw (targets, then the prior)
    failure: str | None = None
    stored: bool = False

    @property
    def cost(self) -> float:
        return float(np.sum(np.square(self.vector)))

    def as_dict(self) -> dict[str, Any]:
        return {
            "type": "evaluation",
            "index": self.index,
            "purpose": self.purpose,
            "u": list(self.u),
            "values": self.values,
            "quantities": self.quantities,
            "residuals": self.residuals,
            "vector": list(self.vector),
            "cost": self.cost,
            "failure": self.failure,
        }


@dataclass(frozen=True)
class Calibration:
    """The answer: the fitted parameters and what the fit says about them (the package's
    docstring); ``converged``: the optimiser stopped on its tolerance, not on its budget."""

    params: BogieParams
    unknowns: list[dict[str, Any]]
    targets: list[dict[str, Any]]
    converged: bool
    message: str
    evaluations: int
    cost: float
    sensitivity: list[list[float]]
    singular_values: list[float]
    unidentified: list[dict[str, Any]]
    settings: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {
            "type": "calibration",
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "converged": self.converged,
            "message": self.message,
            "evaluations": self.evaluations,
            "cost": self.cost,
            "params": self.params.model_dump(),
            "unknowns": self.unknowns,
            "targets": self.targets,
            "sensitivity": {
                "targets": [t["key"] for t in self.targets if t["quantity"] not in _NOT_RELATIVE],
                "unknowns": [u["name"] for u in self.unknowns],
                "matrix": self.sensitivity,
            },
            "singular_values": self.singular_values,
            "unidentified": self.unidentified,
            "settings": self.settings,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Calibration:
        """The result read back from its record (:meth:`as_dict`) or from a finished
        ``bogie.calibration`` document, whose ``evaluations`` lists the evaluation records
        instead of counting the optimiser's (:func:`fit_evaluations` counts them there)."""
        if data.get("format") != FORMAT or data.get("version") != FORMAT_VERSION:
            raise InputError(
                f"not a {FORMAT} version {FORMAT_VERSION} document: format "
                f"{data.get('format')!r}, version {data.get('version')!r}"
            )
        if data.get("finished") is False:
            raise InputError("the calibration has not finished: its document holds no result")
        evaluations = data["evaluations"]
        return cls(
            params=BogieParams(**data["params"]),
            unknowns=list(data["unknowns"]),
            targets=list(data["targets"]),
            converged=data["converged"],
            message=data["message"],
            evaluations=evaluations
            if isinstance(evaluations, int)
            else fit_evaluations(evaluations),
            cost=data["cost"],
            sensitivity=data["sensitivity"]["matrix"],
            singular_values=data["singular_values"],
            unidentified=data["unidentified"],
            settings=dict(data["settings"]),
        )


def fit_evaluations(records: Sequence[Mapping[str, Any]]) -> int:
    """The least squares' evaluations (:attr:`Calibration.evaluations`) among the evaluation
    records of a calibration, in the order :func:`calibrate` yields them: without a search,
    all of them (the start is the least squares' first); with one, those after the search's,
    and the start before them where the least squares began there (it is yielded once, first,
    so the first after the search is then no start)."""
    purposes = [r["purpose"] for r in records if is_evaluation(r)]
    if "search" not in purposes:
        return len(purposes)
    after = purposes[len(purposes) - purposes[::-1].index("search") :]
    return len(after) + (0 if after[:1] == ["start"] else 1)


def calibration_document(
    request: Mapping[str, Any], records: Sequence[Mapping[str, Any]]
) -> dict[str, Any]:
    """The ``bogie.calibration`` document (``bogie calibrate --out``, the service's result):
    the result's fields (:meth:`Calibration.as_dict`) once the fit has ended (``finished``),
    the request (:func:`request_record`) and every evaluation record."""
    result = next((r for r in records if r.get("type") == "calibration"), None)
    head = (
        dict(result)
        if result is not None
        else {"type": "calibration", "format": FORMAT, "version": FORMAT_VERSION}
    )
    evaluations = [dict(r) for r in records if is_evaluation(r)]
    return {
        **head,
        "finished": result is not None,
        "request": dict(request),
        "evaluations": evaluations,
    }


def is_evaluation(record: Mapping[str, Any]) -> bool:
    return record.get("type") == "evaluation"


def light_evaluation(record: dict[str, Any]) -> dict[str, Any]:
    """A record as the rest of a calibration document reads it: an evaluation only as one
    (the evaluations are written one by one)."""
    return {"type": "evaluation"} if is_evaluation(record) else record


def evaluations_csv_rows(records: Sequence[Mapping[str, Any]]) -> Iterator[list[Any]]:
    """The evaluations as CSV rows, the header first: index, purpose, cost, failure, the
    unknowns' values, the quantities, the targets' residuals."""
    evaluations = [r for r in records if is_evaluation(r)]
    if not evaluations:
        return
    names = list(evaluations[0]["values"])
    quantities = list(next((e["quantities"] for e in evaluations if e["quantities"]), {}))
    keys = list(next((e["residuals"] for e in evaluations if e["residuals"]), {}))
    yield [
        "index",
        "purpose",
        "cost",
        "failure",
        *names,
        *quantities,
        *(f"residual_{k}" for k in keys),
    ]
    for e in evaluations:
        found, residuals = e["quantities"], e["residuals"] or {}
        yield [
            e["index"],
            e["purpose"],
            f"{e['cost']:.10g}",
            e["failure"] or "",
            *(f"{e['values'][n]:.12g}" for n in names),
            *(_cell(found.get(q)) for q in quantities),
            *(_cell(residuals.get(k)) for k in keys),
        ]


def _cell(value: Any) -> str:
    return "" if value is None else f"{value:.12g}" if isinstance(value, float) else str(value)


def _calibration(problem: Problem, result: FitResult, settings: dict[str, Any]) -> Calibration:
    values = problem.values(result.u)
    found = result.payload["quantities"]
    targets = []
    for target, residual in zip(problem.targets, result.residuals, strict=False):
        computed = found[target.key]
        entry: dict[str, Any] = {
            "key": target.key,
            "quantity": target.quantity,
            "speed": target.speed,
            "unit": QUANTITIES[target.quantity].unit,
            "value": target.value,
            "weight": target.weight,
            "computed": computed,
            "residual": residual,
            "relative_error": None
            if target.quantity in _NOT_RELATIVE
            else (computed - float(target.value)) / float(target.value),
        }
        if target.protocol is not None:
            entry["protocol"] = target.as_dict()["protocol"]
        if target.quantity in (*_CONSTRAINTS, ATTRACTOR):
            entry["met"] = (
                residual == 0.0 if target.quantity == ATTRACTOR else (computed == target.value)
            )
            entry["margin_met"] = residual == 0.0
        if target.quantity == SYMMETRY_MARGIN:
            entry["met"] = computed >= float(target.value)
        if target.quantity == ASYMMETRIC_WINDOW:
            entry["met"] = computed <= float(target.value)
        if target.quantity in (*PATH_ENDS, LYAPUNOV):
            extra = "precision" if target.quantity in PATH_ENDS else "spread"
            entry[extra] = found[f"{target.key}_{extra}"]
        if target.quantity == "hopf_type":
            entry["cycle_offset"] = found["hopf_cycle_offset"]
        if target.quantity == "branch_point_kind":
            entry["lead"] = found["branch_point_kind_lead"]
        targets.append(entry)
    unknowns = []
    for unknown, u, u0 in zip(problem.unknowns, result.u, problem.u_base, strict=True):
        at = "low" if u <= AT_BOUND else "high" if u >= 1 - AT_BOUND else None
        unknowns.append(
            {
                "name": unknown.name,
                "low": unknown.low,
                "high": unknown.high,
                "scale": "log" if unknown.log else "linear",
                "start": unknown.from_u(u0),
                "fitted": values[unknown.name],
                "at_bound": at,
            }
        )
    sensitivity, singular, unidentified = _identifiability(problem, result, found, values)
    return Calibration(
        problem.params.replace(**values),
        unknowns,
        targets,
        converged=result.status > 0,
        message=result.message,
        evaluations=result.evaluations,
        cost=float(np.sum(np.square(result.residuals))),
        sensitivity=sensitivity,
        singular_values=singular,
        unidentified=unidentified,
        settings=settings,
    )


def _identifiability(
    problem: Problem, result: FitResult, found: Mapping[str, Any], values: Mapping[str, float]
) -> tuple[list[list[float]], list[float], list[dict[str, Any]]]:
    """The sensitivities d ln(quantity) / d ln(parameter) at the answer (rows: the targets
    but the constraints), the singular values of the weighted ones, and the
    combinations (unit vectors in d ln(parameter)) they leave free."""
    equal = [i for i, t in enumerate(problem.targets) if t.quantity not in _NOT_RELATIVE]
    d_u = np.array([k.d_u(values[k.name]) for k in problem.unknowns])
    weights = np.array([problem.targets[i].weight for i in equal])
    # residual = weight * (q - value) / value: d ln q / du = J * value / (weight * q).
    scale = np.array(
        [
            float(problem.targets[i].value)
            / (problem.targets[i].weight * found[problem.targets[i].key])
            for i in equal
        ]
    )
    sensitivity = result.jacobian[equal] * scale[:, None] * d_u[None, :]
    _, singular, vt = np.linalg.svd(sensitivity * weights[:, None], full_matrices=True)
    top = float(singular[0]) if singular.size and singular[0] > 0 else 1.0
    levels = np.zeros(vt.shape[0])
    levels[: singular.size] = singular
    unidentified = []
    for k in range(vt.shape[0]):
        if levels[k] <= IDENTIFIED * top:
            vector = vt[k] / vt[k][np.argmax(np.abs(vt[k]))]
            combination = {
                u.name: float(c)
                for u, c in zip(problem.unknowns, vector, strict=True)
                if abs(c) > 1e-3
            }
            unidentified.append({"singular_value": float(levels[k]), "combination": combination})
    return sensitivity.tolist(), [float(s) for s in singular], unidentified
