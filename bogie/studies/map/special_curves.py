"""The curves of C (the fold of cycles, the nonlinear critical speed), of D (where the stable
symmetric cycles end) and of G (where the cycles born at A first touch a flange; and of each
later grazing on their branch, G2, G3, ...: a strike of a flange beginning or ending)
continued over a second parameter of the bogie.

At the first value of the parameter the point is found as the map's grid finds it (the branch
from the Hopf point, :func:`bogie.studies.calibrate.model_quantities`' path). At each next value
the branch is not followed again from A: it is restarted at the previous point's orbit and
followed a few steps each way until the same special point (for G the same strike of the same
flange) is located again (:func:`bogie.dynamics.point_curves.follow_point_curve`). So each
point costs a few cycles, not the branch from A.

The parameter moves on a fine grid (``points`` values from start to stop, the map's grid among
them); where the point is not found again the curve ends there, with the reason, or, where it
meets another point of its kind (the curve of D where the stretch of unstable symmetric cycles
between two pitchforks closes), turns back and goes on from that other point back over the
values.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from bogie.dynamics.events import GRAZING
from bogie.dynamics.orbits import OrbitPoint, OrbitSettings
from bogie.dynamics.point_curves import (
    CurveEnd,
    CurveTurn,
    Cusp,
    GrazingMeeting,
    MultiplierCrossing,
    first_special,
    follow_point_curve,
)
from bogie.errors import BogieError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE
from bogie.studies.branches import is_critical_fold, max_abs_yw1, strike_name
from bogie.studies.calibrate.measure import ends_stable_symmetric
from bogie.studies.continuation import ContinuationOptions, branch_settings, start_from_hopf
from bogie.studies.cost import STATE_SCALE
from bogie.studies.map import unit_of, with_value
from bogie.studies.simulate import SECTIONS

RECORD_TYPES = {
    "fold": "fold_curve",
    "branch_point": "branch_point_curve",
    "grazing": "grazing_curve",
}


def first_point(
    params: BogieParams, curve: str, settings: OrbitSettings, order: int = 1
) -> tuple[OrbitPoint, OrbitPoint]:
    """The special point of ``curve`` on the branch from the Hopf point (for "grazing" the
    ``order``-th grazing met), and the branch point before it (their difference is the
    branch's direction there)."""
    start = start_from_hopf(params, _options(settings), settings=settings)
    past_fold = False
    grazings = 0

    def accept(point: OrbitPoint) -> bool:
        nonlocal past_fold, grazings
        assert point.special is not None
        if curve == "branch_point" and past_fold and ends_stable_symmetric(point):
            return True
        past_fold = past_fold or is_critical_fold(point)
        if curve == "grazing" and point.special.kind == GRAZING:
            grazings += 1
            return grazings == order
        return curve == "fold" and is_critical_fold(point)

    return first_special(start, settings, accept, section=SECTIONS)


def _options(settings: OrbitSettings) -> ContinuationOptions:
    return ContinuationOptions(v_min=settings.mu_min, v_max=settings.mu_max)


def special_curve(
    params: BogieParams,
    parameter: str,
    values: list[float],
    curve: str,
    v_min: float,
    v_max: float,
    order: int = 1,
) -> Iterator[dict[str, Any]]:
    """The records of the curve of ``curve`` ("fold": C, "branch_point": D, "grazing": G, the
    ``order``-th grazing on the branch from A) over ``values`` of ``parameter``, then its end
    record; each record says its curve and order."""
    unit = unit_of(parameter)
    settings = branch_settings(ContinuationOptions(v_min=v_min, v_max=v_max))
    try:
        found, before = first_point(
            with_value(params, parameter, values[0]), curve, settings, order
        )
    except BogieError as exc:
        yield {
            "type": "special_curve_end",
            "curve": curve,
            "order": order,
            "parameter": parameter,
            "reason": f"none at {parameter} = {values[0]:.6g}: {exc}",
            "points": 0,
        }
        return

    def met(
        record_type: str, item: GrazingMeeting | MultiplierCrossing | CurveTurn | Cusp, **more: Any
    ) -> dict[str, Any]:
        """The record of a codimension-2 point on the curve (``more``: its own fields)."""
        return {
            "type": record_type,
            "curve": curve,
            "order": order,
            "parameter": parameter,
            "unit": unit,
            "value": item.second,
            "speed": item.first,
            **more,
            "precision": item.precision,
        }

    for item in follow_point_curve(
        BOGIE,
        lambda value: with_value(params, parameter, value).to_vector(1.0),
        0,
        values,
        found,
        before,
        settings,
        state_scale=STATE_SCALE,
        name=parameter,
    ):
        if isinstance(item, CurveEnd):
            yield {
                "type": "special_curve_end",
                "curve": curve,
                "order": order,
                "parameter": parameter,
                "reason": item.reason,
                "points": item.points,
            }
            return
        if isinstance(item, GrazingMeeting):
            yield met(
                "curve_grazing", item, kind=item.kind, switching_function=item.switching_function
            )
            continue
        if isinstance(item, MultiplierCrossing):
            multiplier = [item.multiplier.real, item.multiplier.imag]
            yield met("curve_crossing", item, kind=item.kind, multiplier=multiplier)
            continue
        if isinstance(item, CurveTurn | Cusp):
            yield met("curve_turn" if isinstance(item, CurveTurn) else "cusp", item)
            continue
        point, special = item.point, item.point.special
        assert special is not None
        yield {
            "type": RECORD_TYPES[curve],
            "order": order,
            "parameter": parameter,
            "unit": unit,
            "value": item.second,
            "speed": point.value,
            "period": point.period,
            "amplitude": max_abs_yw1(with_value(params, parameter, item.second), point),
            "kind": special.kind,
            "precision": special.precision,
            "strike": strike_name(special.as_dict()),
        }


def special_curve_task(
    params: BogieParams, options: Any, curve: str, order: int = 1
) -> Iterator[dict[str, Any]]:
    """A map's curve of ``curve`` (the ``order``-th grazing's for "grazing") as an executor's
    task (its options a MapOptions)."""
    return special_curve(
        params,
        options.parameter,
        options.curve_values(),
        curve,
        options.v_min,
        options.v_max,
        order,
    )
