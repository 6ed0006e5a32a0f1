"""The ``bogie.calibration`` JSON format (version 2) as pydantic models: the records a
calibration streams (each evaluation of the model, then the answer) and its document (the
answer's fields once it has finished, the request and every evaluation). Values in the units
of docs/model.md."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field

from bogie.model.params import BogieParams
from bogie.studies.formats import Entry

Purpose = Literal["start", "step", "jacobian", "sensitivity", "search"]
Bound = Literal["low", "high"]


class EvaluationRecord(Entry):
    """One run of the model: the unknowns' values, the quantities there, the residuals (null
    where the model could not be evaluated: ``failure`` says why)."""

    type: Literal["evaluation"]
    index: int
    purpose: Purpose
    u: list[float] = Field(description="the unknowns scaled to [0, 1]")
    values: dict[str, float] = Field(description="the unknowns' values, by name")
    quantities: dict[str, Any] = Field(description="the computed quantities, by target key")
    residuals: dict[str, float] | None
    vector: list[float] = Field(description="what the optimiser saw: targets, then the prior")
    cost: float
    failure: str | None


class UnknownEntry(Entry):
    name: str
    low: float
    high: float
    scale: Literal["log", "linear"]
    start: float
    fitted: float
    at_bound: Bound | None = Field(description="the bound it sits on, if any")


class TargetEntry(Entry):
    """A target beside what the fit computed for it."""

    key: str
    quantity: str
    speed: float | None = Field(description="[m/s]")
    unit: str
    value: float | str
    weight: float
    computed: float | str | None
    residual: float
    relative_error: float | None = Field(
        description="null for a constraint, a class or an exponent"
    )
    protocol: dict[str, Any] | None = None
    met: bool | None = None
    margin_met: bool | None = None
    precision: float | None = Field(None, description="a path end's [m/s]")
    spread: float | None = Field(None, description="a Lyapunov target's [1/s]")
    cycle_offset: float | None = None
    lead: float | None = None


class Sensitivity(Entry):
    targets: list[str] = Field(description="the rows: d ln(quantity)")
    unknowns: list[str] = Field(description="the columns: d ln(parameter)")
    matrix: list[list[float]]


class Unidentified(Entry):
    singular_value: float
    combination: dict[str, float] = Field(description="a unit vector in d ln(parameter)")


class CalibrationRecord(Entry):
    """The answer: the fitted parameters and what the fit says about them."""

    type: Literal["calibration"]
    format: Literal["bogie.calibration"]
    version: Literal[2]
    converged: bool = Field(description="stopped on its tolerance, not on its budget")
    message: str
    evaluations: int = Field(description="the least squares' evaluations")
    cost: float
    params: BogieParams
    unknowns: list[UnknownEntry]
    targets: list[TargetEntry]
    sensitivity: Sensitivity
    singular_values: list[float]
    unidentified: list[Unidentified]
    settings: dict[str, Any]


CalibrationStreamRecord = Annotated[
    EvaluationRecord | CalibrationRecord, Field(discriminator="type")
]


class CalibrationDocument(Entry):
    """The answer's fields (absent until ``finished``), the request and every evaluation."""

    type: Literal["calibration"]
    format: Literal["bogie.calibration"]
    version: Literal[2]
    finished: bool
    request: dict[str, Any] = Field(description="the calibration's request")
    evaluations: list[EvaluationRecord]
    converged: bool | None = None
    message: str | None = None
    cost: float | None = None
    params: BogieParams | None = None
    unknowns: list[UnknownEntry] | None = None
    targets: list[TargetEntry] | None = None
    sensitivity: Sensitivity | None = None
    singular_values: list[float] | None = None
    unidentified: list[Unidentified] | None = None
    settings: dict[str, Any] | None = None
