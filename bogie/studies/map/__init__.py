"""Critical-speed maps: the special speeds of the bogie against a second parameter. At each
value of the parameter (a grid from ``start`` to ``stop``), the Hopf point A of the stationary
solution (the linear critical speed V_A, its frequency and its type), the fold of cycles C on
the branch born there (the nonlinear critical speed V_C: hunting exists above it) and the
symmetry-breaking point D where the stable symmetric cycles end (V_D), as the calibration
measures them (:func:`bogie.studies.calibrate.model_quantities`).

The Hopf curve is also continued in the plane of the parameter and the speed
(:func:`hopf_curve`: pseudo-arclength, so that it may turn back), with its type at each point
and the generalised Hopf points GH (there the fold of cycles is born from A) located along it.
The curves of C and D are continued too, on a finer grid of the parameter
(:mod:`bogie.studies.map.special_curves`: each point from the previous one's orbit, not from A).
Between two neighbouring values of the grid the map brackets what changes (:func:`map_changes`):
the type of the Hopf point, and a special point found at one value and not at the next.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, ValidationInfo, field_validator, model_validator

from bogie.errors import ConvergenceError, ParameterError
from bogie.model.params import PARAMETER_NAMES, BogieParams
from bogie.studies.figure_style import SPEED_NAMES
from bogie.studies.options import Flags, Speed, StudyOptions, above_v_min, parse_names

# The parameters a map can vary: the continuous ones (spin_preload is a model variant).
CONTINUOUS = tuple(name for name in PARAMETER_NAMES if name != "spin_preload")
# Parameters moved together, in proportion: the first takes the map's value, the others keep
# their ratios to it in the bogie mapped. A conical profile's cone: its conicity, contact angle
# and roll parameter (all three the cone's angle for a true cone, as in gao2012).
GROUPS: dict[str, tuple[str, ...]] = {"cone": ("lam", "delta0", "sigma")}
MAPPED = CONTINUOUS + tuple(GROUPS)
Parameter = Literal[MAPPED]  # type: ignore[valid-type]
# The special points a map follows, and the quantities each is measured by (the calibration's
# names: bogie.studies.calibrate.quantities).
CURVES: dict[str, tuple[str, ...]] = {
    "hopf": ("hopf_speed", "hopf_frequency", "hopf_type"),
    "fold": ("fold_speed", "fold_period", "fold_amplitude"),
    "branch_point": ("branch_point_speed", "branch_point_period", "branch_point_amplitude"),
    "grazing": ("grazing_speed", "grazing_period", "grazing_amplitude"),
}
CURVE_NAMES = tuple(CURVES)
# What a map follows unless asked: the critical speeds A, C and D.
DEFAULT_CURVES = ("hopf", "fold", "branch_point")
Curve = Literal[CURVE_NAMES]  # type: ignore[valid-type]
MAX_VALUES = 200
MAX_CURVE_POINTS = 1000
MAX_STRIKES = 8


class MapOptions(StudyOptions):
    """The critical speeds against a parameter: at each of count values of the parameter from
    start to stop (in its unit), the Hopf point A and its type, the fold of cycles C and the
    symmetry-breaking point D, within the speeds v_min to v_max."""

    parameter: Parameter = Field(
        description="the parameter varied: a field of the bogie's parameters, or a group "
        "moved together in proportion (cone: lam, delta0 and sigma)",
        json_schema_extra={"example": "k0"},
    )
    start: float = Field(
        description="its first value, in its unit", json_schema_extra={"example": 1.0e7}
    )
    stop: float = Field(description="its last value", json_schema_extra={"example": 2.0e7})
    count: int = Field(9, ge=2, le=MAX_VALUES, description="values from start to stop")
    curves: Annotated[list[Curve], Flags(parse=parse_names, metavar="CURVE,...")] = Field(
        list(DEFAULT_CURVES),
        min_length=1,
        description="the special points followed: hopf (A), fold (C), branch_point (D), "
        "grazing (G: where the cycles born at A first touch a flange)",
    )
    strikes: int = Field(
        1,
        ge=1,
        le=MAX_STRIKES,
        description="how many grazings of the branch from A (at the first value) are followed "
        "as curves, in the order met: G, G2, G3, ... (each where a strike of a flange begins or "
        "ends; 1: G alone)",
    )
    curve_points: int = Field(
        100,
        ge=2,
        le=MAX_CURVE_POINTS,
        description="values of the parameter along each continued curve of C, D and G (the "
        "grid's among them); the Hopf curve's steps are at most 1/curve_points of the plane "
        "of the ranges",
    )
    v_min: Speed = Field(40.0, description="lowest speed searched [m/s]")
    v_max: Speed = Field(140.0, description="highest speed searched [m/s]")

    @field_validator("v_max")
    @classmethod
    def _range(cls, v_max: float, info: ValidationInfo) -> float:
        return above_v_min(v_max, info)

    @field_validator("curves")
    @classmethod
    def _once(cls, curves: list[str]) -> list[str]:
        if len(set(curves)) != len(curves):
            raise ValueError(f"each curve once; got {curves}")
        return curves

    @model_validator(mode="after")
    def _strikes_of_the_grazing_curve(self) -> MapOptions:
        if self.strikes > 1 and "grazing" not in self.curves:
            raise ValueError(
                f"strikes = {self.strikes} follows grazing curves: add grazing to the curves"
            )
        return self

    @model_validator(mode="after")
    def _values(self) -> MapOptions:
        if self.start == self.stop:
            raise ValueError(f"start and stop must differ; both are {self.start:g}")
        base = self.params.build()
        for end in (self.start, self.stop):
            try:
                with_value(base, self.parameter, end)
            except (ParameterError, ValueError) as exc:
                raise ValueError(f"{self.parameter} = {end:g} is not allowed: {exc}") from None
        return self

    def values(self) -> list[float]:
        """The parameter's values, from start to stop."""
        return [float(v) for v in np.linspace(self.start, self.stop, self.count)]

    def curve_values(self) -> list[float]:
        """The values along a continued curve of C or D: about ``curve_points`` from start to
        stop, the grid's among them (each of its intervals cut into equal steps)."""
        per = max(1, -(-(self.curve_points - 1) // (self.count - 1)))
        return [float(v) for v in np.linspace(self.start, self.stop, (self.count - 1) * per + 1)]


def map_point(
    params: BogieParams,
    parameter: str,
    value: float,
    curves: Sequence[str],
    v_min: float,
    v_max: float,
) -> dict[str, Any]:
    """The special speeds of the bogie with ``parameter`` set to ``value``: the quantities of
    each of ``curves`` (:data:`CURVES`), None where the model has no such point in ``[v_min,
    v_max]``, with the reason in ``unreached`` (by curve); where A is there but its type test
    fails (beside a double Hopf point), ``hopf_type`` None and the reason in
    ``hopf_type_failure``."""
    from bogie.studies.calibrate import UnreachableError, model_quantities

    bogie = with_value(params, parameter, value)
    wanted = list(curves)
    unreached: dict[str, str] = {}
    found: dict[str, Any] = {}
    type_failure: str | None = None
    while wanted:
        names = [q for curve in wanted for q in CURVES[curve]]
        if type_failure is not None:
            names.remove("hopf_type")
        try:
            found = model_quantities(bogie, names, v_min=v_min, v_max=v_max)
            break
        except UnreachableError as exc:
            if exc.quantity == "hopf_type":
                type_failure = exc.reason
                continue
            curve = next((c for c in CURVES if exc.quantity in CURVES[c]), None)
            if curve not in wanted and not (curve == "fold" and "branch_point" in wanted):
                raise  # (a quantity no curve asked for names: not this map's to explain)
            if curve in wanted:
                unreached[curve] = exc.reason
                wanted.remove(curve)
            # (D is measured on the branch past C: no C, no D)
            if curve == "fold" and "branch_point" in wanted:
                unreached["branch_point"] = f"no V_C to go on from: {exc.reason}"
                wanted.remove("branch_point")
            # (no Hopf point: no branch from it either)
            if curve == "hopf":
                for other in wanted:
                    unreached[other] = "no Hopf point to continue the cycles from"
                wanted = []
    return {
        "type": "map_point",
        "parameter": parameter,
        "unit": unit_of(parameter),
        "value": value,
        **{q: found.get(q) for curve in curves for q in CURVES[curve]},
        "unreached": unreached,
        **({} if type_failure is None else {"hopf_type_failure": type_failure}),
    }


def map_changes(points: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """What changes between neighbouring points (in the order of their values): the Hopf
    point's type (a generalised Hopf point GH lies between), and each special point found at
    one value and not at the next (``appears``, ``disappears``)."""
    ordered = sorted(points, key=lambda p: p["value"])
    changes = []
    for before, after in itertools.pairwise(ordered):
        between = [before["value"], after["value"]]
        kinds = before.get("hopf_type"), after.get("hopf_type")
        if None not in kinds and kinds[0] != kinds[1]:
            changes.append(
                {
                    "kind": "generalised_hopf",
                    "curve": "hopf",
                    "between": between,
                    "before": kinds[0],
                    "after": kinds[1],
                }
            )
        for curve, (speed, *_) in CURVES.items():
            if speed not in before or speed not in after:
                continue
            had, has = before[speed] is not None, after[speed] is not None
            if had != has:
                changes.append(
                    {
                        "kind": "disappears" if had else "appears",
                        "curve": curve,
                        "between": between,
                        "before": before[speed],
                        "after": after[speed],
                    }
                )
    return changes


def told_by_the_curve(
    changes: list[dict[str, Any]], double_hopf: Sequence[dict[str, Any]]
) -> list[dict[str, Any]]:
    """The grid's changes, with each change of the Hopf type that brackets a double Hopf or
    zero-Hopf point of the continued Hopf curve told for what it is: ``critical_pair``, another
    eigenvalue crosses first at A from there on (the grid's A is the first crossing of any, so
    its two ends are not one pair's). gao2012 along kpy from 8e5 to 9e5 N/m turns so from
    supercritical at 6.1 Hz to subcritical at 4.3 Hz; a GH the curve finds is its own record."""
    told = []
    for change in changes:
        low, high = change["between"]
        if change["kind"] == "generalised_hopf" and any(
            low <= point["value"] <= high for point in double_hopf
        ):
            change = {**change, "kind": "critical_pair"}
        told.append(change)
    return told


def critical_speed_map(params: BogieParams, options: MapOptions) -> list[dict[str, Any]]:
    """The map's points, one after the other in this process (the study runs them in
    parallel: :mod:`bogie.studies.map.study`)."""
    return [
        map_point(params, options.parameter, v, options.curves, options.v_min, options.v_max)
        for v in options.values()
    ]


def point_task(
    params: BogieParams,
    parameter: str,
    value: float,
    curves: Sequence[str],
    v_min: float,
    v_max: float,
) -> Iterator[dict[str, Any]]:
    """One point of a map as an executor's task (in a worker process)."""
    yield map_point(params, parameter, value, curves, v_min, v_max)


def with_value(params: BogieParams, parameter: str, value: float) -> BogieParams:
    """The bogie with ``parameter`` (a field, or one of :data:`GROUPS`) at ``value``: a group's
    first member at it, the others in their ratios to the first in ``params``."""
    members = GROUPS.get(parameter)
    if members is None:
        return params.replace(**{parameter: value})
    first = getattr(params, members[0])
    if first == 0:
        raise ParameterError(f"{parameter}: {members[0]} is 0, the others have no ratio to it")
    return params.replace(**{m: getattr(params, m) * value / first for m in members})


def curve_name(curve: str, order: int = 1) -> str:
    """The name of a curve's speed: V_A, V_C, V_D, V_G; the later grazings' V_G2, V_G3, ..."""
    return f"{SPEED_NAMES[curve]}{order if order > 1 else ''}"


def unit_of(parameter: str) -> str:
    """The unit of a bogie parameter (its field's; a group's first member's)."""
    parameter = GROUPS.get(parameter, (parameter,))[0]
    extra = BogieParams.model_fields[parameter].json_schema_extra
    assert isinstance(extra, dict)
    return str(extra["unit"])


# The records of the Hopf curve continued in (parameter, speed), beside the grid's points.
CURVE_RECORDS = ("hopf_curve", "generalised_hopf", "double_hopf", "hopf_curve_end")
CURVE_STEP = 0.02  # of the plane of the ranges: at most, and at least curve_points across it
CURVE_POINTS = 2 * MAX_CURVE_POINTS  # at most


def hopf_curve(params: BogieParams, options: MapOptions) -> Iterator[dict[str, Any]]:
    """The Hopf curve continued in the plane of the parameter and the speed (pseudo-arclength:
    :func:`bogie.dynamics.hopf_curve.follow_hopf_curve`) from the Hopf point at ``start``
    toward ``stop``, with the type of each point (the test of
    :func:`bogie.studies.stationary.hopf_type`: the first Lyapunov coefficient where it is
    defined, else the small cycle's side) and the generalised Hopf points GH located between
    them; records ``hopf_curve`` (one per point), ``generalised_hopf`` and, last,
    ``hopf_curve_end`` (why it ended)."""
    from bogie.dynamics.hopf_curve import (
        DoubleHopf,
        GeneralisedHopf,
        HopfCurvePoint,
        follow_hopf_curve,
    )
    from bogie.model.system import BOGIE
    from bogie.studies.stationary import StationaryOptions, hopf_point, hopf_type

    name, unit = options.parameter, unit_of(options.parameter)
    first = with_value(params, name, options.start)
    try:
        hopf = hopf_point(first, StationaryOptions(v_min=options.v_min, v_max=options.v_max))
    except ConvergenceError as exc:
        yield {"type": "hopf_curve_end", "parameter": name, "reason": str(exc), "points": 0}
        return

    def test(value: float, point: Any) -> float:
        """> 0 subcritical, < 0 supercritical (HopfType's rule)."""
        found = hopf_type(with_value(params, name, value), point)
        return found.l1 if found.l1 is not None else -found.cycle_slope

    low, high = sorted((options.start, options.stop))
    # (the parameter vector: the speed, then the parameters)
    index = [1 + PARAMETER_NAMES.index(member) for member in GROUPS.get(name, (name,))]
    for item in follow_hopf_curve(
        BOGIE,
        first.to_vector(1.0),
        0,
        index,
        hopf,
        (options.v_min, options.v_max),
        (low, high),
        toward=options.stop,
        step=min(CURVE_STEP, 1 / options.curve_points),
        max_step=min(5 * CURVE_STEP, 1 / options.curve_points),
        max_points=CURVE_POINTS,
        kind=test,
    ):
        if isinstance(item, HopfCurvePoint):
            assert item.kind is not None
            yield {
                "type": "hopf_curve",
                "parameter": name,
                "unit": unit,
                "value": item.second,
                "hopf_speed": item.hopf.value,
                "hopf_frequency": item.hopf.frequency_hz,
                "hopf_type": "subcritical" if item.kind > 0 else "supercritical",
                "type_test": item.kind,
            }
        elif isinstance(item, GeneralisedHopf):
            yield {
                "type": "generalised_hopf",
                "parameter": name,
                "unit": unit,
                "value": item.second,
                "hopf_speed": item.hopf.value,
                "precision": item.precision,
                "speed_precision": item.first_precision,
            }
        elif isinstance(item, DoubleHopf):
            yield {
                "type": "double_hopf",
                "kind": item.kind,
                "parameter": name,
                "unit": unit,
                "value": item.second,
                "hopf_speed": item.hopf.value,
                "hopf_frequency": item.hopf.frequency_hz,
                "other_frequency": item.other_frequency / (2 * math.pi),
                "precision": item.precision,
                "speed_precision": item.first_precision,
            }
        else:
            yield {
                "type": "hopf_curve_end",
                "parameter": name,
                "reason": item.reason,
                "points": item.points,
            }
