"""The ``bogie.simulation`` JSON format (version 1) as a pydantic model: one integration at
one speed, its samples and its section crossings (SI units: m, rad, m/s, rad/s, s)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from bogie.model.params import BogieParams
from bogie.studies.formats import Entry, Status, StepStatisticsEntry
from bogie.studies.options import Method, StateName


class CrossingsEntry(Entry):
    t: list[float] = Field(description="[s]")
    section: list[Literal[1, 2]] = Field(description="Σ1 or Σ2")
    y: list[list[float]] = Field(description="the state at each crossing")


class SimulationDocument(Entry):
    """The bogie integrated at one speed."""

    format: Literal["bogie.simulation"]
    version: Literal[1]
    speed: float = Field(description="[m/s]")
    params: BogieParams
    state_names: list[StateName] = Field(description="the order of a state's components")
    method: Method
    rtol: float
    atol: float
    status: Status
    message: str
    t_final: float = Field(description="where the integration ended [s]")
    y_final: list[float]
    last_step: float = Field(description="the last step's size [s]")
    stats: StepStatisticsEntry
    peaks: list[float] = Field(description="max |x_i| over the integration")
    t: list[float] = Field(description="the sample times [s]")
    y: list[list[float]] = Field(description="the samples, one state each")
    crossings: CrossingsEntry
