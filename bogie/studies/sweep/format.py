"""The ``bogie.sweep`` JSON format (version 1) as pydantic models: one record per speed (what
the service streams as a job's events) and the document (what ``--out`` writes and the
service's result serves). Lengths in m, angles in rad, speeds in m/s."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from bogie.model.params import BogieParams
from bogie.studies.formats import (
    ClassificationEntry,
    Entry,
    Status,
    StepStatisticsEntry,
    TransitionEntry,
)
from bogie.studies.options import StateName

Direction = Literal["up", "down"]
Points = dict[StateName, list[float]]


class SweepRecordEntry(Entry):
    """The motion at one speed of one direction."""

    speed: float = Field(description="[m/s]")
    direction: Direction
    index: int = Field(description="its position along its direction's path")
    refined: bool = Field(description="a bisection point between grid speeds (refine)")
    sigma1: Points = Field(description="the kept components at the Σ1 crossings (yt >= 0)")
    sigma2: Points = Field(description="at the Σ2 crossings (yt < 0), not mirrored")
    amplitude: dict[StateName, float | None] = Field(
        description="max |value| of each kept component while recording"
    )
    classification: ClassificationEntry
    period: float | None = Field(description="[s] of periodic motion (its Σ1 points' time)")
    stats: StepStatisticsEntry
    status: Status
    message: str
    final_state: list[float] = Field(description="the 14 state components at the end")
    carried_state: list[float] = Field(
        description="the state handed to the next speed (at the last Σ1 crossing)"
    )
    chunk: int = Field(description="which parallel chunk of its direction computed it")
    recomputed: bool = Field(description="on the true path after a chunk's speculative start")


class SweepChunkEntry(Entry):
    """A run of consecutive records of one parallel chunk, in path order."""

    direction: Direction
    chunk: int
    first_index: int
    first_speed: float = Field(description="[m/s]")
    speeds: int
    recomputed: int = Field(description="of its speeds, those computed again at its seam")


class SweepDocument(Entry):
    """A sweep: its bogie, its settings, its records and what changes along them."""

    format: Literal["bogie.sweep"]
    version: Literal[1]
    params: BogieParams
    settings: dict[str, Any] = Field(description="the request's options, all of them")
    components: list[StateName] = Field(description="the components kept at the crossings")
    records: list[SweepRecordEntry]
    transitions: list[TransitionEntry]
    chunks: list[SweepChunkEntry]
