"""The curves of C (the fold of cycles, the nonlinear critical speed) and of D (where the stable
symmetric cycles end) continued over a second parameter of the bogie.

At the first value of the parameter the point is found as the map's grid finds it (the branch
from the Hopf point, :func:`bogie.studies.calibrate.model_quantities`' path). At each next value
the branch is not followed again from A: it is restarted at the previous point's orbit, corrected
with the projection of its state on the branch's direction there held fixed (the speed and the
period free, so that a fold that moved either way is reached), and followed a few steps each
way until the special point of the same kind is located again (the continuation's own
locator). So each point costs a few cycles, not the branch from A.

The parameter moves on a fine grid (``points`` values from start to stop, the map's grid among
them), so the curve cannot turn back in the parameter; where the point is not found again the
curve ends there, with the reason.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from bogie.dynamics.events import FOLD
from bogie.dynamics.orbits import OrbitPoint, OrbitSettings
from bogie.dynamics.periodic import Start, follow_branch, start_from_guess
from bogie.errors import BogieError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE
from bogie.studies.branches import is_critical_fold, max_abs_yw1
from bogie.studies.calibrate.measure import ends_stable_symmetric
from bogie.studies.continuation import ContinuationOptions, branch_settings, start_from_hopf
from bogie.studies.cost import STATE_SCALE
from bogie.studies.map import unit_of, with_value
from bogie.studies.simulate import SECTIONS

SEARCH_POINTS = 12  # branch points followed each way from a restart before it gives up
HALVINGS = 3  # a step of the parameter where the point is lost is halved at most this often
RECORD_TYPES = {"fold": "fold_curve", "branch_point": "branch_point_curve"}


def first_point(
    params: BogieParams, curve: str, settings: OrbitSettings
) -> tuple[OrbitPoint, OrbitPoint]:
    """The special point of ``curve`` on the branch from the Hopf point, and the branch point
    before it (their difference is the branch's direction there)."""
    start = start_from_hopf(params, _options(settings), settings=settings)
    previous: OrbitPoint | None = None
    past_fold = False
    for point in follow_branch(start, settings, section=SECTIONS):
        if curve == "fold" and is_critical_fold(point) and previous is not None:
            return point, previous
        if (
            curve == "branch_point"
            and past_fold
            and ends_stable_symmetric(point)
            and previous is not None
        ):
            return point, previous
        past_fold = past_fold or is_critical_fold(point)
        if point.special is None:
            previous = point
    raise BogieError(f"the branch from the Hopf point has no {curve} point in the speeds")


def _options(settings: OrbitSettings) -> ContinuationOptions:
    return ContinuationOptions(v_min=settings.mu_min, v_max=settings.mu_max)


def next_point(
    params: BogieParams, found: OrbitPoint, before: OrbitPoint, settings: OrbitSettings
) -> tuple[OrbitPoint, OrbitPoint]:
    """The special point of ``found``'s kind near ``found`` for the bogie ``params``: the
    branch restarted at ``found``'s orbit (``before``, the branch point before it, gives the
    direction whose projection is held) and followed each way, the side the speed falls on
    first for a fold (its minimum)."""
    assert found.special is not None
    kind = found.special.kind
    step = found.state - before.state
    guess = start_from_guess(
        BOGIE,
        params.to_vector(1.0),
        0,
        found.state,
        found.period,
        found.value,
        second=(found.state + step, found.value),
        state_scale=STATE_SCALE,
        settings=settings,
        symmetric=found.symmetric,
    )
    directions = [guess.direction, -guess.direction]
    if kind == FOLD:
        first = next(follow_branch(guess, settings, max_points=1))
        if first.tangent_direction > 0:  # (the speed rises along the direction: C is behind)
            directions.reverse()
    for direction in directions:
        start = Start(guess.shooting, guess.corrected, direction)
        previous: OrbitPoint | None = None
        try:
            for point in follow_branch(start, settings, max_points=SEARCH_POINTS):
                special = point.special
                if special is not None and special.kind == kind and previous is not None:
                    if kind != FOLD or special.turn == found.special.turn:
                        return point, previous
                if special is None:
                    previous = point
        except BogieError:
            continue
    raise BogieError(f"no {kind} within {SEARCH_POINTS} branch points each way")


def _reach(
    params: BogieParams,
    parameter: str,
    last: float,
    value: float,
    found: OrbitPoint,
    before: OrbitPoint,
    settings: OrbitSettings,
    halvings: int,
) -> tuple[OrbitPoint, OrbitPoint]:
    """The point at ``value`` from the one at ``last``; where it is not found again, through
    the value halfway first (at most ``halvings`` times in a row)."""
    try:
        return next_point(with_value(params, parameter, value), found, before, settings)
    except BogieError:
        if halvings == 0:
            raise
    middle = (last + value) / 2
    found, before = _reach(params, parameter, last, middle, found, before, settings, halvings - 1)
    return _reach(params, parameter, middle, value, found, before, settings, halvings - 1)


def special_curve(
    params: BogieParams,
    parameter: str,
    values: list[float],
    curve: str,
    v_min: float,
    v_max: float,
) -> Iterator[dict[str, Any]]:
    """The records of the curve of ``curve`` ("fold": C, "branch_point": D) over ``values``
    of ``parameter``, then its end record."""
    unit = unit_of(parameter)
    settings = branch_settings(ContinuationOptions(v_min=v_min, v_max=v_max))
    produced = 0
    reason = "reached the last value"
    try:
        found, before = first_point(with_value(params, parameter, values[0]), curve, settings)
    except BogieError as exc:
        values, reason = [], f"none at {parameter} = {values[0]:.6g}: {exc}"
    for k, value in enumerate(values):
        if k > 0:
            try:
                found, before = _reach(
                    params, parameter, values[k - 1], value, found, before, settings, HALVINGS
                )
            except BogieError as exc:
                reason = f"lost after {parameter} = {values[k - 1]:.6g}: {exc}"
                break
        assert found.special is not None
        produced += 1
        yield {
            "type": RECORD_TYPES[curve],
            "parameter": parameter,
            "unit": unit,
            "value": value,
            "speed": found.value,
            "period": found.period,
            "amplitude": max_abs_yw1(with_value(params, parameter, value), found),
            "kind": found.special.kind,
            "precision": found.special.precision,
        }
    yield {
        "type": "special_curve_end",
        "curve": curve,
        "parameter": parameter,
        "reason": reason,
        "points": produced,
    }


def special_curve_task(params: BogieParams, options: Any, curve: str) -> Iterator[dict[str, Any]]:
    """A map's curve of ``curve`` as an executor's task (its options a MapOptions)."""
    return special_curve(
        params, options.parameter, options.curve_values(), curve, options.v_min, options.v_max
    )
