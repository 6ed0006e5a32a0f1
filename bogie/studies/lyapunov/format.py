"""The ``bogie.lyapunov`` JSON format (version 1) as a pydantic model."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from bogie.model.params import BogieParams
from bogie.studies.formats import ClassificationEntry, Entry, LyapunovEntry


class LyapunovDocument(Entry):
    """The k largest exponents at one speed beside the motion they were averaged on."""

    format: Literal["bogie.lyapunov"]
    version: Literal[1]
    speed: float = Field(description="[m/s]")
    params: BogieParams
    settings: dict[str, Any] = Field(description="the options it was computed with")
    classification: ClassificationEntry = Field(
        description="the motion over the first seconds after the transient"
    )
    lyapunov: LyapunovEntry
    lyapunov_check: LyapunovEntry | None = Field(
        description="the largest exponent from a second trajectory"
    )
