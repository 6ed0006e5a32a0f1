"""The ``bogie.continuation`` JSON format (version 2), which the stationary study and the
continuation write, as pydantic models: their records (what the service streams as a job's
events: the Hopf point, the root locus, then the branches' starts, orbits and ends) and the
document. Speeds in m/s, lengths in m, times in s, complex numbers as [real, imaginary]."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field

from bogie.dynamics.events import SPECIAL_KINDS
from bogie.model.params import BogieParams
from bogie.studies.formats import Entry

Complex = tuple[float, float]
SpecialKind = Literal[SPECIAL_KINDS]  # type: ignore[valid-type]
# The labels of special points (bogie.studies.branches: the paper's letters where it has them).
Label = Literal["C", "F", "D", "BP", "PD", "NS", "G"]
BranchKind = Literal["first", "asymmetric", "doubled", "mirror"]


class HopfRecord(Entry):
    """The Hopf point A of the stationary solution: the first record."""

    type: Literal["hopf"]
    value: float = Field(description="its speed [m/s]")
    eigenvalue: Complex = Field(description="the critical pair's upper eigenvalue [1/s]")
    frequency: float = Field(description="its imaginary part [rad/s]")
    frequency_hz: float = Field(description="[Hz]")
    crossing_speed: float = Field(description="d Re(lambda) / dV [1/m]")
    direction: Literal["stability lost", "stability gained"] = Field(
        description="as the speed rises"
    )
    state: list[float] = Field(description="the stationary state there")
    hopf_type: Literal["supercritical", "subcritical"]
    hopf_test: str = Field(description="how the type was told")
    l1: float | None = Field(description="the first Lyapunov coefficient, where it is defined")
    cycle_slope: float = Field(description="d V / d amplitude of the cycles born there [m/s/m]")


class StationaryRecord(Entry):
    """One speed of the root locus of the stationary solution."""

    type: Literal["stationary"]
    value: float = Field(description="[m/s]")
    state: list[float]
    eigenvalues: list[Complex] = Field(description="by decreasing real part [1/s]")
    critical: Complex = Field(description="the pair followed from the first speed [1/s]")
    rightmost: Complex = Field(description="[1/s]")
    stable: bool


class Origin(Entry):
    """The special point a branch starts at."""

    value: float = Field(description="[m/s]")
    branch: int
    kind: SpecialKind | None


class BranchRecord(Entry):
    """A branch of the tree begins."""

    type: Literal["branch"]
    branch: int
    parent: int | None
    origin: Origin | None
    kind: BranchKind
    symmetric: bool = Field(description="continued on the half-period map")
    mirror_of: int | None = Field(description="a mirror branch: the branch it is the image of")


class StrikeEntry(Entry):
    """A local extremum of a switching function over an orbit (a flange strike)."""

    switching_function: int
    extremum: Literal["max", "min"]
    phase: float = Field(description="its time after the orbit's state over the period")
    value: float = Field(description="the switching function there [m^2]")
    ordinal: int = Field(description="1 for the deepest of its kind, then in time order")
    side: int = Field(description="+1, -1: the sign of its wheelset's lateral displacement")


class SpecialEntry(Entry):
    """What makes an orbit special, and how well that is known."""

    kind: SpecialKind
    label: Label
    precision: float = Field(description="the width of the bracket that holds it [m/s]")
    located_by: str = Field(description="the test function and method, or why not refined")
    refined: bool
    stable_before: bool
    stable_after: bool
    turn: Literal["minimum", "maximum"] | None = Field(description="a fold's kind of turn")
    switching_function: int | None = Field(description="a grazing's switching function")
    extremum: Literal["max", "min"] | None
    switching_name: str | None
    strike: int | None = Field(description="the ordinal of the strike that grazes")
    phase: float | None
    side: int | None


class OrbitRecord(Entry):
    """One periodic orbit of a branch (a special point is one of its own)."""

    type: Literal["orbit"]
    branch: int
    value: float = Field(description="[m/s]")
    state: list[float] = Field(description="a point of the orbit")
    period: float = Field(description="[s]")
    symmetric: bool
    stable: bool
    multipliers: list[Complex] = Field(description="Floquet multipliers, by decreasing modulus")
    half_multipliers: list[Complex] | None = Field(
        description="of the half-period map (symmetric orbits)"
    )
    trivial_multiplier_error: float = Field(description="distance of the nearest to 1 from 1")
    peaks: list[float] = Field(description="max |x_i| at the samples")
    switching_extrema: list[tuple[float, float]] = Field(
        description="each switching function's largest and smallest value [m^2]"
    )
    switching_strikes: list[StrikeEntry]
    special: SpecialEntry | None
    newton_iterations: int
    max_abs_yw1: float = Field(description="exact, at the zeros of dyw1 [m]")
    sigma1_yt: list[float] = Field(description="the orbit's Σ1 points [m]")
    sigma1_yw1: list[float]
    sigma2_yt: list[float] = Field(description="its Σ2 points, not mirrored [m]")
    sigma2_yw1: list[float]
    orbit_yw1: list[float] = Field(description="samples over one period [m]")
    orbit_dyw1: list[float] = Field(description="[m/s]")


class BranchEndRecord(Entry):
    """A branch of the tree ends."""

    type: Literal["branch_end"]
    branch: int
    points: int
    reason: str


ContinuationRecord = Annotated[
    HopfRecord | StationaryRecord | BranchRecord | OrbitRecord | BranchEndRecord,
    Field(discriminator="type"),
]


class BranchEnd(Entry):
    points: int
    reason: str


class BranchEntry(Entry):
    """A branch with how it ended (None: not ended)."""

    branch: int
    parent: int | None
    origin: Origin | None
    kind: BranchKind
    symmetric: bool
    mirror_of: int | None
    end: BranchEnd | None


class SpecialPointRow(Entry):
    """One row of the table of special points."""

    label: Label
    kind: SpecialKind
    branch: int
    speed: float = Field(description="[m/s]")
    precision: float = Field(description="[m/s]")
    period: float = Field(description="[s]")
    max_abs_yw1: float = Field(description="[m]")
    stable_before: bool
    stable_after: bool
    refined: bool
    leading_multiplier: Complex
    located_by: str
    strike: str | None = Field(description="a grazing's strike, in words")


class ContinuationDocument(Entry):
    """The Hopf point, the root locus, the periodic points of every branch, the branches and
    the table of special points."""

    format: Literal["bogie.continuation"]
    version: Literal[2]
    settings: dict[str, Any] = Field(description="the request's options, all of them")
    params: BogieParams | None
    hopf: HopfRecord | None
    branch_stationary: list[StationaryRecord]
    branch_periodic: list[OrbitRecord]
    branches: list[BranchEntry]
    special_points: list[SpecialPointRow]
