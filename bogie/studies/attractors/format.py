"""The ``bogie.attractors`` JSON format (version 1) as pydantic models: one record per speed
(in the order of the speeds) and the document (the records, and each attractor's track over
the speeds). States in the units of docs/model.md (m, rad, m/s, rad/s)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from bogie.dynamics.ensemble import KINDS
from bogie.model.params import BogieParams
from bogie.studies.formats import Entry

AttractorKind = Literal[KINDS]  # type: ignore[valid-type]


class AttractorDescription(Entry):
    """What an attractor is (a mirror pair counts as one, with two members)."""

    name: str = Field(description="its name (a1, a2, ...), carried from speed to speed in a map")
    kind: AttractorKind
    label: str = Field(description="in words: 'periodic 1/1, asymmetric pair'")
    points: tuple[int, int] | None = Field(description="a cycle's points on Σ1 and on Σ2")
    symmetric: bool = Field(description="its own mirror image (else a pair of mirror images)")
    amplitude: dict[str, float] = Field(
        description="largest |value| of each kept component over its points on the sections"
    )
    section1: list[list[float]] = Field(
        description="its points on Σ1 (one period of a cycle, the cloud of irregular motion, "
        "the state at rest), kept components"
    )
    section2: list[list[float]] = Field(description="its points on Σ2, mirrored: R(Σ2)")
    states: list[list[float]] = Field(
        description="a state on each member, all components: the next speed starts there too"
    )


class AttractorEntry(AttractorDescription):
    """One attractor at one speed of a map, with its basin."""

    fraction: float = Field(description="of the random starts that settled on it (its basin)")
    standard_error: float = Field(description="of the fraction: sqrt(f (1 - f) / starts)")
    members: list[int] = Field(description="random starts on each member of the pair")
    found_from_previous: bool = Field(
        description="the previous speed's attractors, started again, settled on it too"
    )


class SmallestHunting(Entry):
    """The smallest random start that ended in hunting (any motion but rest)."""

    size: float = Field(description="its largest component over the box's half-width")
    start: dict[str, float] = Field(description="its components in the box")


class SpeedAttractorsRecord(Entry):
    """The attractors at one speed."""

    type: Literal["speed_attractors"]
    speed: float = Field(description="[m/s]")
    starts: int = Field(description="random starts")
    attractors: list[AttractorEntry] = Field(description="in the order first met")
    unresolved: int = Field(description="random starts not settled within the budget")
    unresolved_reasons: dict[str, int] = Field(description="how many for each reason")
    smallest_hunting: SmallestHunting | None = Field(description="null: none hunts")
    simulated_seconds: float = Field(description="integrated at this speed, all starts [s]")


class AttractorTrack(Entry):
    """Where one named attractor was found."""

    name: str
    label: str = Field(description="at the first speed it was found at")
    speeds: list[float] = Field(description="[m/s], in the order of the speeds")
    fractions: list[float] = Field(description="its basin fraction at each of those speeds")


class AttractorsDocument(Entry):
    """An attractor map: the bogie, the settings, the speeds' records, the attractors' tracks."""

    format: Literal["bogie.attractors"]
    version: Literal[1]
    params: BogieParams
    settings: dict[str, object] = Field(description="the request's options, all of them")
    speeds: list[SpeedAttractorsRecord] = Field(description="in the order of the speeds")
    tracks: list[AttractorTrack] = Field(description="in the order first found")
