"""The ``bogie.map`` JSON format (version 1) as pydantic models: one record per value of the
parameter (in the order computed) and the document (the points in the order of the values,
and what changes between neighbours). Speeds in m/s, periods in s, amplitudes in m."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field

from bogie.model.params import BogieParams
from bogie.studies.formats import Entry
from bogie.studies.map import Curve


class MapPointRecord(Entry):
    """The special speeds at one value of the parameter (null: not followed, or not there)."""

    type: Literal["map_point"]
    parameter: str
    unit: str = Field(description="the parameter's unit")
    value: float = Field(description="the parameter's value, in its unit")
    hopf_speed: float | None = Field(None, description="V_A, the linear critical speed")
    hopf_frequency: float | None = Field(None, description="of the Hopf pair [Hz]")
    hopf_type: Literal["supercritical", "subcritical"] | None = None
    fold_speed: float | None = Field(None, description="V_C, the nonlinear critical speed")
    fold_period: float | None = None
    fold_amplitude: float | None = Field(None, description="max |yw1| of the cycle at C")
    branch_point_speed: float | None = Field(None, description="V_D")
    branch_point_period: float | None = None
    branch_point_amplitude: float | None = None
    grazing_speed: float | None = Field(None, description="V_G, the cycles' first flange contact")
    grazing_period: float | None = None
    grazing_amplitude: float | None = None
    unreached: dict[Curve, str] = Field(
        description="the followed special points the model has not there, and why"
    )
    hopf_type_failure: str | None = Field(
        None, description="why A's type is not known where A is (its test failed)"
    )


class HopfCurveRecord(Entry):
    """A point of the Hopf curve continued in the plane of the parameter and the speed."""

    type: Literal["hopf_curve"]
    parameter: str
    unit: str
    value: float = Field(description="the parameter's value, in its unit")
    hopf_speed: float = Field(description="V_A there")
    hopf_frequency: float = Field(description="of the Hopf pair [Hz]")
    hopf_type: Literal["supercritical", "subcritical"]
    type_test: float = Field(
        description="the test whose sign is the type (> 0 subcritical): the first Lyapunov "
        "coefficient where it is defined, else minus the small cycle's (V - V_A) / A [m/s/m]"
    )


class GeneralisedHopfRecord(Entry):
    """Where the Hopf point's type changes along the curve (codimension 2: GH)."""

    type: Literal["generalised_hopf"]
    parameter: str
    unit: str
    value: float = Field(description="the parameter's value there")
    hopf_speed: float = Field(description="V_A there")
    precision: float = Field(description="the width of its last bracket in the parameter")
    speed_precision: float = Field(description="and in the speed [m/s]")


class DoubleHopfRecord(Entry):
    """Where another eigenvalue crosses the imaginary axis on the Hopf curve (codimension 2):
    a second pair (double Hopf) or a real one (zero-Hopf). Beyond it the curve's pair is no
    longer the first to cross: the grid's A belongs to the other."""

    type: Literal["double_hopf"]
    kind: Literal["double_hopf", "zero_hopf"]
    parameter: str
    unit: str
    value: float = Field(description="the parameter's value there")
    hopf_speed: float = Field(description="the speed there [m/s]")
    hopf_frequency: float = Field(description="of the curve's pair [Hz]")
    other_frequency: float = Field(description="of the other pair [Hz] (0: a real one)")
    precision: float = Field(description="the width of its last bracket in the parameter")
    speed_precision: float = Field(description="and in the speed [m/s]")


class HopfCurveEndRecord(Entry):
    """Why the Hopf curve ended (it left the ranges, the budget, a step that failed)."""

    type: Literal["hopf_curve_end"]
    parameter: str
    reason: str
    points: int


# Which of its kind on the branch from A a continued curve's point is (G2: the second grazing).
Order = Annotated[
    int, Field(ge=1, description="which of its kind on the branch from A (G2: the second grazing)")
]


class SpecialCurveRecord(Entry):
    """A point of the curve of C (``fold_curve``), of D (``branch_point_curve``) or of G
    (``grazing_curve``) continued over the parameter."""

    type: Literal["fold_curve", "branch_point_curve", "grazing_curve"]
    order: Order = 1
    parameter: str
    unit: str
    value: float = Field(description="the parameter's value, in its unit")
    speed: float = Field(description="V_C or V_D there [m/s]")
    period: float = Field(description="of the cycle there [s]")
    amplitude: float = Field(description="max |yw1| of the cycle there [m]")
    kind: str = Field(description="the special point's kind (a fold; D: how the cycles end)")
    precision: float = Field(description="the width of its last bracket in the speed [m/s]")
    strike: str | None = Field(None, description="G: which strike of which flange grazes")


class CurveMeetingRecord(Entry):
    """The fields every codimension-2 point on a curve of C, D or G has (the records below)."""

    order: Order = 1
    parameter: str
    unit: str
    value: float = Field(description="the parameter's value there, in its unit")
    speed: float = Field(description="the speed there [m/s]")
    precision: float = Field(description="of the value, in its unit")


class CuspRecord(CurveMeetingRecord):
    """Where the curve of C, lost, meets a fold of the other turn: a cusp of cycles, estimated
    from the closing gap between the two folds at its last points."""

    type: Literal["cusp"]
    curve: Literal["fold"]


class CurveGrazingRecord(CurveMeetingRecord):
    """Where the orbit of a curve's point reaches a flange, or leaves it (codimension 2:
    grazing_fold on the curve of C, grazing_symmetry_breaking on D's, ...)."""

    type: Literal["curve_grazing"]
    kind: str = Field(description="grazing_ and the point's kind")
    curve: Literal["fold", "branch_point"]
    switching_function: int = Field(description="which flange (0: wheelset 1's, 1: 2's)")


class CurveCrossingRecord(CurveMeetingRecord):
    """Where another Floquet multiplier of a curve's orbit crosses the unit circle (codimension
    2: fold_symmetry_breaking, a fold-pitchfork, where the curves of C and D meet;
    fold_period_doubling, a fold-flip; fold_neimark_sacker; ...)."""

    type: Literal["curve_crossing"]
    kind: str = Field(description="the curve's kind and the crossing's, joined by _")
    curve: Literal["fold", "branch_point"]
    multiplier: tuple[float, float] = Field(
        description="the crossing multiplier there (real, imaginary; of the half-period map on "
        "a symmetric cycle)"
    )


class CurveTurnRecord(CurveMeetingRecord):
    """Where the curve of D or G turns back in the parameter: its point meets another of its
    kind on the branch (two pitchforks bounding a stretch of unstable symmetric cycles that
    closes, two grazings of one strike) and both vanish past it; the curve goes on from the
    other one, back over the values."""

    type: Literal["curve_turn"]
    curve: Literal["branch_point", "grazing"]


class SpecialCurveEndRecord(Entry):
    """Why a curve of C, D or G ended (the last value, or where the point was lost)."""

    type: Literal["special_curve_end"]
    curve: Literal["fold", "branch_point", "grazing"]
    order: Order = 1
    parameter: str
    reason: str
    points: int


MapRecord = Annotated[
    MapPointRecord
    | HopfCurveRecord
    | GeneralisedHopfRecord
    | DoubleHopfRecord
    | HopfCurveEndRecord
    | SpecialCurveRecord
    | CuspRecord
    | CurveGrazingRecord
    | CurveCrossingRecord
    | CurveTurnRecord
    | SpecialCurveEndRecord,
    Field(discriminator="type"),
]


class MapChange(Entry):
    """What changes between two neighbouring values of the parameter."""

    kind: Literal["critical_pair", "generalised_hopf", "appears", "disappears"]
    curve: Curve
    between: tuple[float, float] = Field(description="the two values it lies between")
    before: Any
    after: Any


class MapDocument(Entry):
    """A critical-speed map: the bogie, the settings, the points, the changes between them."""

    format: Literal["bogie.map"]
    version: Literal[1]
    params: BogieParams = Field(description="the bogie, before the parameter is varied")
    settings: dict[str, Any] = Field(description="the request's options, all of them")
    parameter: str
    unit: str = Field(description="the parameter's unit")
    points: list[MapPointRecord] = Field(description="in the order of the values")
    changes: list[MapChange]
    hopf_curve: list[HopfCurveRecord] = Field(description="in the order continued")
    generalised_hopf: list[GeneralisedHopfRecord]
    double_hopf: list[DoubleHopfRecord] = Field(
        [], description="where another eigenvalue crosses on the Hopf curve"
    )
    hopf_curve_end: HopfCurveEndRecord | None = Field(description="null: not continued")
    fold_curve: list[SpecialCurveRecord] = Field(description="C's, in the order of the values")
    branch_point_curve: list[SpecialCurveRecord] = Field(description="D's, in that order")
    grazing_curve: list[SpecialCurveRecord] = Field(
        [], description="G's (then G2's, ...), in that order"
    )
    cusps: list[CuspRecord] = Field([], description="where the curve of C meets another fold")
    curve_grazings: list[CurveGrazingRecord] = Field(
        [], description="where a curve's orbit reaches or leaves a flange"
    )
    curve_crossings: list[CurveCrossingRecord] = Field(
        [], description="where another multiplier of a curve's orbit crosses the unit circle"
    )
    curve_turns: list[CurveTurnRecord] = Field(
        [], description="where the curve of D or G turns back in the parameter"
    )
    curve_ends: list[SpecialCurveEndRecord] = Field(description="one per curve of C, D or G")
