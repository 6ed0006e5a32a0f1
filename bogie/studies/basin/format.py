"""The ``bogie.basin`` JSON format (version 1) as pydantic models: the records (an attractor
when a row first meets it, then the row) and the document (the grid, the attractors, each
basin's share of the cells). States in the units of docs/model.md (m, rad, m/s, rad/s)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from bogie.model.params import BogieParams
from bogie.studies.attractors.format import AttractorDescription
from bogie.studies.formats import Entry


class BasinAttractorRecord(AttractorDescription):
    """An attractor of the image, when a row first meets it (named in that order)."""

    type: Literal["basin_attractor"]


class BasinRowRecord(Entry):
    """One row of the image: the attractor each cell settles on."""

    type: Literal["basin_row"]
    row: int = Field(description="from the first y value")
    y: float = Field(description="the row's value of the component up")
    cells: list[str | None] = Field(description="each cell's attractor, null: unresolved")
    simulated_seconds: float = Field(description="integrated for the row, all cells [s]")


BasinRecord = Annotated[BasinAttractorRecord | BasinRowRecord, Field(discriminator="type")]


class BasinAxis(Entry):
    """One axis of the image."""

    component: str = Field(description="a state component (docs/model.md section 1)")
    values: list[float] = Field(description="from the first to the last")


class BasinDocument(Entry):
    """A basin image: the bogie, the settings, the axes, the attractors and the cells."""

    format: Literal["bogie.basin"]
    version: Literal[1]
    params: BogieParams
    settings: dict[str, object] = Field(description="the request's options, all of them")
    speed: float = Field(description="[m/s]")
    x: BasinAxis
    y: BasinAxis
    attractors: list[BasinAttractorRecord] = Field(description="in the order first met")
    cells: list[list[str | None]] = Field(description="cells[row][column], by the y values")
    fractions: dict[str, float] = Field(description="each attractor's share of the cells")
    unresolved: float = Field(description="the share of the cells not settled")
