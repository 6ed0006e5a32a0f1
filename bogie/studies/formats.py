"""The entries the studies' JSON documents share, as pydantic models: what a document holds,
with units, for the service's OpenAPI schema and for readers of the files. The core writes
plain dicts (``as_dict``); each study's format module (``ROOM/format.py``) describes its own
records and document from these, and a test validates real ones against them (so that a
model and what the core writes cannot drift apart)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from bogie.dynamics.classify import IRREGULAR, PERIODIC, STATIONARY, TRANSIENT
from bogie.dynamics.integration import STATUS_NAMES

MotionKind = Literal[STATIONARY, TRANSIENT, PERIODIC, IRREGULAR]  # type: ignore[valid-type]
STATUSES = tuple(STATUS_NAMES.values())
Status = Literal[STATUSES]  # type: ignore[valid-type]


class Entry(BaseModel):
    """An entry exactly as the core writes it: a key it does not write is refused."""

    model_config = ConfigDict(extra="forbid")


class ClassificationEntry(Entry):
    """What the motion at one speed is (``Classification.as_dict``)."""

    kind: MotionKind
    points: tuple[int, int] | None = Field(
        description="periodic motion: its distinct points on Σ1 and on Σ2"
    )
    symmetric: bool | None = Field(description="null where it cannot be told (no points)")
    asymmetry: float | None = Field(
        description="the distance the symmetry decision compared with its tolerance (null: "
        "point sets too unequal to compare)"
    )
    amplitude: float = Field(description="largest |component| over the scale it was measured in")
    label: str = Field(description="the class in words: 'periodic 1/1, symmetric'")


class StepStatisticsEntry(Entry):
    """The work of one integration (``StepStatistics.as_dict``)."""

    steps: int = Field(description="accepted steps")
    rejected_steps: int
    rhs_evaluations: int
    switches_located: int = Field(description="steps cut to end on a switching point")
    crossings: int = Field(description="section crossings located")


class TransitionEntry(Entry):
    """A candidate bifurcation between two consecutive speeds of one direction."""

    direction: Literal["up", "down"]
    before: float = Field(description="the speed before the change [m/s]")
    after: float = Field(description="the speed after it [m/s]")
    label: str = Field(description="what changed, in words")
    kind_before: str = Field(description="the classification's label before")
    kind_after: str = Field(description="and after")


class LyapunovEntry(Entry):
    """The Lyapunov exponents with their running estimates (``LyapunovResult.as_dict``)."""

    method: str
    exponents: list[float] = Field(description="largest first [1/s]")
    error: list[float] = Field(description="spread of each over the last quarter [1/s]")
    times: list[float] = Field(description="since the end of the transient [s]")
    running: list[list[float]] = Field(description="the estimates at those times [1/s]")
