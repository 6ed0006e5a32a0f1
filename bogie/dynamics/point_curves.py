"""Curves of special points of periodic orbits in two parameters (a first one, continued along
each branch, and a second one stepped): folds of cycles, symmetry-breaking pitchforks, period
doublings, Neimark-Sacker points and grazings, each followed from one value of the second
parameter to the next. Generic: any :class:`System`.

A point is not followed by a defining system of its own: at each next value the branch is
restarted just before the previous point's orbit, corrected with the projection on the
branch's direction there held fixed (the first parameter and the period free, so that a point
that moved either way is reached), and followed a few steps each way until the continuation's
own locator finds the special point of the same identity again (:func:`same_point`). So each
point costs a few cycles, and every kind the branch continuation locates can be followed,
grazings of each strike among them.

The second parameter moves on the values given; where the point is not found again, the step
is halved a few times, then the curve ends with the reason, or turns back (below).
A fold that stays nondegenerate persists as a function of the second parameter (the implicit
function theorem on its defining system), so a fold curve turns back in it only where its fold
degenerates, at a cusp, where it meets the fold of the other turn: a fold curve lost there
yields the cusp (:class:`Cusp`). The curves of the other kinds turn back where their crossing
becomes tangential in the first parameter (a multiplier that only touches its value, a strike
that only touches the surface): there the point meets another of its kind on the branch (two
pitchforks bounding a stretch of instability that closes, two grazings of one strike), and both
vanish past it. A curve lost there yields the turn (:class:`CurveTurn`) and goes on from that
other point back over the values.

Along a curve of folds, symmetry-breaking pitchforks, period doublings or branch points the
orbit's other multipliers are watched too (those beside the trivial one and the point's own;
on the half-period map for a symmetric orbit): where one crosses the unit circle between two
values, at +1, at -1 or as a complex pair, the codimension-2 point is located
(:class:`MultiplierCrossing`): a fold-pitchfork where a fold of symmetric cycles also breaks
their symmetry, a fold-flip where a fold's cycle also doubles its period, and so on.

A fold-of-cycles curve is also born at a generalised Hopf point (GH) of the Hopf curve: on its
subcritical side the small cycles born at the Hopf point turn back at a fold close by.
:func:`fold_curve_from_generalised_hopf` switches there.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.equilibria import locate_hopf
from bogie.dynamics.events import (
    BRANCH_POINT,
    FOLD,
    GRAZING,
    NEIMARK_SACKER,
    PERIOD_DOUBLING,
    SPECIAL_KINDS,
    SYMMETRY_BREAKING,
)
from bogie.dynamics.integration import Section
from bogie.dynamics.orbits import OrbitPoint, OrbitSettings, SpecialPoint
from bogie.dynamics.periodic import Start, cycle_from_hopf, follow_branch, start_from_guess
from bogie.dynamics.shooting import nontrivial
from bogie.dynamics.system import System
from bogie.errors import BogieError, ConvergenceError

Vector = NDArray[np.float64]
# The parameter vector at a value of the second parameter (the first one's entry is free).
VectorAt = Callable[[float], Vector]
SEARCH_POINTS = 12  # branch points followed each way from a restart before it gives up
HALVINGS = 3  # a step of the second parameter where the point is lost is halved at most this often
SAME_POINT = 100  # two special points closer than this many times their precision are one


@dataclass(frozen=True)
class CurvePoint:
    """A point of a curve: the second parameter's value and the located special orbit there
    (its ``value`` the first parameter's)."""

    second: float
    point: OrbitPoint


@dataclass(frozen=True)
class CurveEnd:
    """Why the curve ended, after how many points."""

    reason: str
    points: int


@dataclass(frozen=True)
class Cusp:
    """Where a fold curve that was lost meets the fold of the other turn on its branch, a cusp
    of cycles (codimension 2): the second and first parameters' values there. Estimated from
    the gap in the first parameter between the two folds at the curve's last points, which
    goes as the distance to the cusp to the power 3/2 (exactly so in the normal form), to
    ``precision`` in the second parameter (how much the estimate moves with one point fewer;
    the distance to the last point where only two are known)."""

    second: float
    first: float
    precision: float


@dataclass(frozen=True)
class CurveTurn:
    """Where a curve turns back in the second parameter: its point meets another of its kind
    on the branch (two pitchforks, two grazings of one strike, ...) and both vanish past it,
    the first and second parameters' values there. Estimated from the gap between the two at
    the curve's last points, which goes as the square root of the distance to the turn, to
    ``precision`` in the second parameter (as a :class:`Cusp`). The curve goes on from the
    other point, back over the values."""

    second: float
    first: float
    precision: float


@dataclass(frozen=True)
class GrazingMeeting:
    """Where the orbit of a curve's special point (a fold, a pitchfork, ...) reaches a
    switching surface, a codimension-2 point (``kind``: "grazing_fold" for a fold, and so
    on): on one side its orbit stays clear of the surface, on the other it touches or crosses
    it. ``switching_function``: which; located to ``precision`` in the second parameter."""

    kind: str
    second: float
    first: float
    switching_function: int
    precision: float


@dataclass(frozen=True)
class MultiplierCrossing:
    """Where another multiplier of a curve's special orbit crosses the unit circle, a
    codimension-2 point: ``kind`` joins the curve's kind and the kind the crossing alone would
    be (in the order of :data:`SPECIAL_KINDS`), e.g. "fold_symmetry_breaking" where a fold
    of symmetric cycles loses its symmetry too (a fold-pitchfork: the curves of C and D meet),
    "fold_period_doubling" (a fold-flip), "fold_neimark_sacker". ``multiplier``: the one
    crossing, nearest its crossing (of the half-period map on a symmetric orbit); located to
    ``precision`` in the second parameter."""

    kind: str
    second: float
    first: float
    multiplier: complex
    precision: float


# A switching function's largest value over an orbit counts as reaching its surface above
# this fraction of its spread over the orbit below zero: a fold that sits at the contact (a
# corner of its branch) is located next to it, 4e-6 of the spread away on the Bautin form
# between stops.
CLEAR = 1e-4
MEETING_PRECISION = 1e-7  # of the second parameter's step, where a meeting is located
CROSSING_BRACKET = 1e-4  # of the step: a multiplier's crossing bisected to this, then interpolated

# The kinds whose own critical multiplier (besides the trivial one) is known, and where it lies
# (on the half-period map for a symmetric orbit): another one crossing is watched on their
# curves.
OWN_MULTIPLIER = {FOLD: 1.0, SYMMETRY_BREAKING: -1.0, PERIOD_DOUBLING: -1.0, BRANCH_POINT: 1.0}


def _beside(point: OrbitPoint) -> NDArray[np.complex128]:
    """The orbit's multipliers (of the half-period map where it is symmetric) without the
    trivial one and the special point's own critical one."""
    assert point.special is not None
    values = point.half_multipliers if point.half_multipliers is not None else point.multipliers
    values = nontrivial(values)
    own = OWN_MULTIPLIER[point.special.kind]
    return np.delete(values, int(np.argmin(np.abs(values - own))))


def _outside(point: OrbitPoint) -> tuple[int, int, int]:
    """How many of the multipliers beside the point's own lie outside the unit circle: real
    beyond +1, real beyond -1, complex."""
    values = _beside(point)
    out = values[np.abs(values) > 1.0]
    real = np.abs(out.imag) <= 1e-12 * np.abs(out)
    return (
        int(np.sum(real & (out.real > 0))),
        int(np.sum(real & (out.real < 0))),
        int(np.sum(~real)),
    )


def _crossing_kind(point: OrbitPoint, category: int) -> tuple[str, complex]:
    """The codimension-2 kind of a crossing of ``category`` (0: at +1, 1: at -1, 2: complex)
    on the curve of ``point``'s kind, and the multiplier nearest that crossing."""
    assert point.special is not None
    values = _beside(point)
    alone = (FOLD, SYMMETRY_BREAKING if point.symmetric else PERIOD_DOUBLING, NEIMARK_SACKER)
    if category == 2:
        values = values[np.abs(values.imag) > 1e-12 * np.abs(values)]
        nearest = values[int(np.argmin(np.abs(np.abs(values) - 1.0)))]
    else:
        nearest = values[int(np.argmin(np.abs(values - (1.0 if category == 0 else -1.0))))]
    kinds = sorted((point.special.kind, alone[category]), key=SPECIAL_KINDS.index)
    return "_".join(kinds), complex(nearest)


def _clear(point: OrbitPoint) -> frozenset[int]:
    """The switching functions whose surfaces the orbit stays clear of."""
    extrema = point.switching_extrema
    return frozenset(
        j
        for j in range(extrema.shape[0])
        if extrema[j, 0] < -CLEAR * max(abs(extrema[j, 1]), abs(extrema[j, 0]))
    )


def same_point(found: SpecialPoint, wanted: SpecialPoint) -> bool:
    """Whether ``found`` is the special point ``wanted`` again: the same kind; for a fold the
    same turn (a minimum stays one), for a grazing the same strike of the same switching
    function (its extremum's kind and ordinal)."""
    if found.kind != wanted.kind:
        return False
    if found.kind == FOLD:
        return found.turn == wanted.turn
    if found.kind == GRAZING:
        return (found.switching_function, found.extremum, found.strike) == (
            wanted.switching_function,
            wanted.extremum,
            wanted.strike,
        )
    return True


def first_special(
    start: Start,
    settings: OrbitSettings,
    accept: Callable[[OrbitPoint], bool],
    *,
    max_points: int | None = None,
    section: Section | None = None,
) -> tuple[OrbitPoint, OrbitPoint]:
    """The first special point the branch from ``start`` meets that ``accept`` takes (asked
    of each special point in turn), and the plain branch point before it (their difference is
    the branch's direction there). ``section``: the branch's (see
    :func:`bogie.dynamics.periodic.follow_branch`)."""
    plain: list[OrbitPoint] = []
    for point in follow_branch(start, settings, max_points=max_points, section=section):
        if point.special is not None and accept(point):
            before = _behind(point, plain)
            if before is not None:
                return point, before
        if point.special is None:
            plain = [*plain[-1:], point]
    raise BogieError("the branch from there meets no such special point in the range")


def _behind(point: OrbitPoint, plain: Sequence[OrbitPoint]) -> OrbitPoint | None:
    """The last of the plain points before ``point`` that is not its orbit (a special point
    located at the end of its bracket is the branch point there)."""
    return next(
        (
            q
            for q in reversed(plain)
            if q.value != point.value or not np.array_equal(q.state, point.state)
        ),
        None,
    )


def next_point(
    system: System,
    base_vector: ArrayLike,
    index: int,
    found: OrbitPoint,
    before: OrbitPoint,
    settings: OrbitSettings,
    *,
    state_scale: ArrayLike | None = None,
) -> tuple[OrbitPoint, OrbitPoint]:
    """The special point ``found`` is (:func:`same_point`) near ``found`` for the parameters
    ``base_vector``: the branch restarted at the orbit of ``before``, the branch point before
    ``found`` (the projection on the direction from it to ``found``, in the state and the first
    parameter, held), and followed each way, for a fold the side the first parameter falls on
    first for a minimum (rises for a maximum). (Restarted at ``found`` itself, a point that
    did not move, such as a grazing before the contact's stiffness acts, would lie at the
    restart, where the locator, which looks between points, does not see it.)"""
    wanted = found.special
    assert wanted is not None
    try:
        guess = start_from_guess(
            system,
            base_vector,
            index,
            before.state,
            before.period,
            before.value,
            second=(found.state, found.value),
            state_scale=state_scale,
            settings=settings,
            symmetric=found.symmetric,
        )
    except np.linalg.LinAlgError as exc:
        raise ConvergenceError(f"the restart at the last point failed: {exc}") from None
    directions = [guess.direction, -guess.direction]
    if wanted.kind == FOLD:
        first = next(follow_branch(guess, settings, max_points=1))
        rises = first.tangent_direction > 0
        if rises == (wanted.turn == "minimum"):  # (the fold lies behind)
            directions.reverse()

    def again(point: OrbitPoint) -> bool:
        assert point.special is not None and wanted is not None
        return same_point(point.special, wanted)

    for direction in directions:
        start = Start(guess.shooting, guess.corrected, direction)
        try:
            return first_special(start, settings, again, max_points=SEARCH_POINTS)
        except BogieError:
            continue
    raise BogieError(f"no {wanted.kind} within {SEARCH_POINTS} branch points each way")


def follow_point_curve(
    system: System,
    vector_at: VectorAt,
    index: int,
    values: Sequence[float],
    found: OrbitPoint,
    before: OrbitPoint,
    settings: OrbitSettings,
    *,
    state_scale: ArrayLike | None = None,
    halvings: int = HALVINGS,
    name: str = "the second parameter",
    turns: int = 1,
) -> Iterator[CurvePoint | Cusp | CurveTurn | GrazingMeeting | MultiplierCrossing | CurveEnd]:
    """The curve of the special point ``found`` (at ``values[0]`` of the second parameter;
    ``before`` the branch point before it) over ``values``: a :class:`CurvePoint` at each,
    then a :class:`CurveEnd`. Where the point is not found again at the next value, the
    values halfway are tried first (at most ``halvings`` times in a row); a fold lost where it
    meets the fold of the other turn yields its :class:`Cusp` before the end; a point of
    another kind lost where it meets another of its kind on the branch yields the
    :class:`CurveTurn`, and the curve goes on from that other point back over the values
    (at most ``turns`` times), its end's reason saying so; where the
    point's orbit reaches a switching surface, or leaves it, between two values, the
    :class:`GrazingMeeting`, and where another of its multipliers crosses the unit circle the
    :class:`MultiplierCrossing`, are yielded before the later point. ``name``: the second
    parameter's, for the end's reason."""

    reached = [(values[0], found, before)]  # (every value reached, the halfway ones too)
    closing_at = (system, vector_at, index, reached)  # (_closing's first arguments)

    def reach(
        last: float, value: float, point: OrbitPoint, prior: OrbitPoint, left: int
    ) -> tuple[OrbitPoint, OrbitPoint]:
        # (then in short steps: near a turn or a cusp the point and its partner lie within
        # one step of the branch, where neither is seen)
        for tried in (settings, _short(settings)):
            try:
                got = next_point(
                    system, vector_at(value), index, point, prior, tried, state_scale=state_scale
                )
                reached.append((value, *got))
                return got
            except BogieError:
                if left == 0 and tried is not settings:
                    raise
        middle = (last + value) / 2
        point, prior = reach(last, middle, point, prior, left - 1)
        return reach(middle, value, point, prior, left - 1)

    def halved(
        low: float,
        high: float,
        point: OrbitPoint,
        prior: OrbitPoint,
        after: OrbitPoint | None,
        side: Callable[[OrbitPoint], bool],
        tolerance: float,
    ) -> _Halved:
        """Bisection between the values low (``point``, ``prior`` the branch point before it)
        and high (``after``) of where ``side`` changes, each middle reached from the low end,
        down to ``tolerance``; it stops where a middle is not reached."""
        wanted = side(point)
        middles: list[tuple[float, OrbitPoint]] = []
        while abs(high - low) > tolerance:
            middle = 0.5 * (low + high)
            try:
                got, got_prior = next_point(
                    system,
                    vector_at(middle),
                    index,
                    point,
                    prior,
                    settings,
                    state_scale=state_scale,
                )
            except BogieError:
                return _Halved(low, high, point, after, middles, complete=False)
            middles.append((middle, got))
            if side(got) == wanted:
                low, point, prior = middle, got, got_prior
            else:
                high, after = middle, got
        return _Halved(low, high, point, after, middles, complete=True)

    def crossing(
        low: float, high: float, point: OrbitPoint, prior: OrbitPoint, after: OrbitPoint
    ) -> list[MultiplierCrossing]:
        """Where the multipliers beside the point's own change how many lie outside the unit
        circle between the values low (``point``) and high (``after``): for each category
        that changed, bisection on its count to :data:`CROSSING_BRACKET` of the step, then
        the crossing multiplier's distance from the circle interpolated to zero across the
        last bracket (the precision: the bracket, or what the multipliers' error, the trivial
        one's, moves the crossing by)."""
        found = []
        tolerance = CROSSING_BRACKET * abs(high - low)
        for category in range(3):
            count = _outside(point)[category]
            if _outside(after)[category] == count:
                continue

            def as_low(q: OrbitPoint, category: int = category, count: int = count) -> bool:
                return _outside(q)[category] == count

            bracket = halved(low, high, point, prior, after, as_low, tolerance)
            a, b, a_point, b_point = bracket.low, bracket.high, bracket.point, bracket.after
            assert b_point is not None
            kind, m_a = _crossing_kind(a_point, category)
            m_b = _crossing_kind(b_point, category)[1]
            d_a, d_b = abs(m_a) - 1.0, abs(m_b) - 1.0
            at = a + (b - a) * d_a / (d_a - d_b) if d_a != d_b else 0.5 * (a + b)
            first = a_point.value + (b_point.value - a_point.value) * (at - a) / (b - a)
            # (the multipliers are known to about the trivial one's error: so is the crossing,
            # through the rate its distance from the circle changes at)
            error = max(a_point.trivial_multiplier_error, b_point.trivial_multiplier_error)
            slope = abs(d_b - d_a) / abs(b - a)
            precision = max(abs(b - a), error / slope if slope > 0 else math.inf)
            found.append(MultiplierCrossing(kind, at, first, m_a, precision))
        return found

    def meeting(
        low: float, high: float, point: OrbitPoint, prior: OrbitPoint, changed: int
    ) -> GrazingMeeting | None:
        """Where function ``changed`` stops (or starts) being clear of the orbit between the
        values low (``point``) and high: bisection; then the function's largest value over the
        orbit extrapolated to zero through the first two values where it was clear (nearer the
        meeting a corner of the branch beside the point shifts its location: the shift between
        the two estimates is the precision)."""
        kind = f"grazing_{point.special.kind}" if point.special is not None else "grazing"
        bracket = halved(
            low,
            high,
            point,
            prior,
            None,
            lambda q: changed in _clear(q),
            MEETING_PRECISION * abs(high - low),
        )
        if not bracket.complete:
            return None
        # (value, the function's largest value over the orbit) where the orbit is clear of it
        clear = [
            (value, float(q.switching_extrema[changed, 0]))
            for value, q in [(low, point), *bracket.middles]
            if changed in _clear(q)
        ]
        low, high = bracket.low, bracket.high
        at = 0.5 * (low + high)
        if len(clear) >= 2:
            (v1, e1), (v2, e2) = clear[:2]
            if e2 != e1:
                at = v2 - e2 * (v2 - v1) / (e2 - e1)
        precision = max(abs(high - low), abs(at - 0.5 * (low + high)))
        return GrazingMeeting(kind, at, bracket.point.value, changed, precision)

    yield CurvePoint(values[0], found)
    for k in range(1, len(values)):
        last, last_before = found, before
        try:
            found, before = reach(values[k - 1], values[k], found, before, halvings)
        except BogieError as exc:
            wanted = found.special
            assert wanted is not None
            lost = CurveEnd(f"lost after {name} = {values[k - 1]:.6g}: {exc}", k)
            if wanted.kind == FOLD:  # (a fold curve turns back only at a cusp: it ends there)
                cusp = _closing(
                    *closing_at, values[k], settings, state_scale, _of_other_turn(wanted), 1.5
                )
                if cusp is not None:
                    yield Cusp(cusp.second, cusp.first, cusp.precision)
                yield lost
                return
            turn = None
            if turns > 0:
                turn = _closing(
                    *closing_at,
                    values[k],
                    settings,
                    state_scale,
                    _again(wanted),
                    0.5,
                )
            if turn is None:
                yield lost
                return
            yield CurveTurn(turn.second, turn.first, turn.precision)
            forward = values[k] - values[k - 1]
            back = [v for v in reversed(values[:k]) if (v - turn.value) * forward < 0]
            for item in follow_point_curve(
                system,
                vector_at,
                index,
                [turn.value, *back],
                *turn.partner,
                settings,
                state_scale=state_scale,
                halvings=halvings,
                name=name,
                turns=turns - 1,
            ):
                if isinstance(item, CurveEnd):
                    reason = f"turned back at {name} = {turn.second:.6g}, then {item.reason}"
                    yield CurveEnd(reason, k + item.points)
                else:
                    yield item
            return
        assert found.special is not None
        if found.special.kind != GRAZING:
            for changed in sorted(_clear(last) ^ _clear(found)):
                met = meeting(values[k - 1], values[k], last, last_before, changed)
                if met is not None:
                    yield met
        if found.special.kind in OWN_MULTIPLIER and _outside(last) != _outside(found):
            yield from crossing(values[k - 1], values[k], last, last_before, found)
        yield CurvePoint(values[k], found)
    yield CurveEnd("reached the last value", len(values))


def partner(
    system: System,
    base_vector: ArrayLike,
    index: int,
    point: OrbitPoint,
    before: OrbitPoint,
    settings: OrbitSettings,
    other: Callable[[SpecialPoint], bool],
    *,
    state_scale: ArrayLike | None = None,
) -> tuple[OrbitPoint, OrbitPoint] | None:
    """The nearest special point that ``other`` takes on the branch of the special point
    ``point`` (``before``: a branch point beside it), and the branch point before it, within
    :data:`SEARCH_POINTS` branch points each way, in steps no longer than the first step of
    ``settings``, then, where none is found, in short ones (:func:`_short`: where two points
    meet they lie close to each other); None where there is none."""

    def taken(candidate: OrbitPoint) -> bool:
        # (not the point itself, located again beside the restart)
        assert candidate.special is not None and point.special is not None
        apart = abs(candidate.value - point.value)
        alike = SAME_POINT * max(candidate.special.precision, point.special.precision)
        return other(candidate.special) and apart > alike

    for steps in (replace(settings, ds_max=settings.ds), _short(settings)):
        try:
            start = start_from_guess(
                system,
                base_vector,
                index,
                point.state,
                point.period,
                point.value,
                second=(before.state, before.value),
                state_scale=state_scale,
                settings=steps,
                symmetric=point.symmetric,
            )
        except (BogieError, np.linalg.LinAlgError):
            return None
        found: list[tuple[OrbitPoint, OrbitPoint]] = []
        for direction in (start.direction, -start.direction):
            try:
                found.append(
                    first_special(
                        Start(start.shooting, start.corrected, direction),
                        steps,
                        taken,
                        max_points=SEARCH_POINTS,
                    )
                )
            except BogieError:
                continue
        if found:
            return min(found, key=lambda pair: abs(pair[0].value - point.value))
    return None


def _short(settings: OrbitSettings) -> OrbitSettings:
    """``settings`` in steps of a quarter of their first: close to where two special points
    meet (a cusp, a turn) they lie within a step of each other, and a step over both sees
    neither."""
    step = settings.ds / 4
    return replace(settings, ds=step, ds_max=step, ds_min=min(settings.ds_min, step))


class _Halved(NamedTuple):
    """A bisection's last bracket (its values, the point at the low end and the one at the
    high end, None where none was reached there), every middle reached with its point, and
    whether it ran to its tolerance."""

    low: float
    high: float
    point: OrbitPoint
    after: OrbitPoint | None
    middles: list[tuple[float, OrbitPoint]]
    complete: bool


def _of_other_turn(wanted: SpecialPoint) -> Callable[[SpecialPoint], bool]:
    """Whether a special point is a fold of the other turn than the fold ``wanted``."""
    return lambda special: special.kind == FOLD and special.turn != wanted.turn


def _again(wanted: SpecialPoint) -> Callable[[SpecialPoint], bool]:
    """Whether a special point is ``wanted`` again (:func:`same_point`)."""
    return lambda special: same_point(special, wanted)


@dataclass(frozen=True)
class _Closing:
    """Where a curve's point and its partner on the branch meet, estimated from their closing
    gap at the curve's last values: the values of both parameters there, the estimate's
    precision, and the partner (with the branch point before it) at the last value where it
    was found, ``value``."""

    second: float
    first: float
    precision: float
    value: float
    partner: tuple[OrbitPoint, OrbitPoint]


def _closing(
    system: System,
    vector_at: VectorAt,
    index: int,
    last: Sequence[tuple[float, OrbitPoint, OrbitPoint]],
    lost: float,
    settings: OrbitSettings,
    state_scale: ArrayLike | None,
    other: Callable[[SpecialPoint], bool],
    power: float,
) -> _Closing | None:
    """Where the curve's point, lost after its last points ``last`` (value, point, the branch
    point before it), meets its partner (the nearest point that ``other`` takes on its
    branch): the gap between the two in the first parameter goes as the distance to the
    meeting to the ``power`` (3/2 at a cusp, 1/2 at a turn), so gap^(1/power) is
    extrapolated to zero through the last two values where both are known (its shift with one
    value fewer: the precision; with two known, the last step's width). None where the gap
    does not close toward the value ``lost`` where the curve was lost."""
    known: list[tuple[float, float, float]] = []  # (value, gap^(1/power), middle of the two)
    partners: list[tuple[float, OrbitPoint, OrbitPoint]] = []
    for value, point, before in last[-3:]:
        found = partner(
            system, vector_at(value), index, point, before, settings, other, state_scale=state_scale
        )
        if found is not None:
            gap = abs(found[0].value - point.value)
            known.append((value, gap ** (1 / power), 0.5 * (found[0].value + point.value)))
            partners.append((value, *found))
    if len(known) < 2:
        return None

    def estimate(
        a: tuple[float, float, float], b: tuple[float, float, float]
    ) -> tuple[float, float]:
        (v1, w1, m1), (v2, w2, m2) = a, b
        if not w2 < w1:
            return math.nan, math.nan
        second = v2 - w2 * (v2 - v1) / (w2 - w1)
        return second, m2 + (m2 - m1) * (second - v2) / (v2 - v1)

    second, first = estimate(known[-2], known[-1])
    v2 = known[-1][0]
    # (a meeting past the last point reached, and not far past where the curve was lost)
    if not (math.isfinite(second) and 0 <= (second - v2) / (lost - v2) <= 2):
        return None
    # (with two values known, the estimate's shift is unknown: within the last step)
    precision = abs(lost - v2)
    if len(known) == 3:
        shift = abs(second - estimate(known[0], known[1])[0])
        precision = shift if math.isfinite(shift) else precision
    value, point, before = partners[-1]
    return _Closing(second, first, precision, value, (point, before))


def start_from_hopf_point(
    system: System,
    base_vector: ArrayLike,
    index: int,
    value: float,
    equilibrium: ArrayLike,
    amplitude: float,
    settings: OrbitSettings,
    *,
    state_scale: ArrayLike | None = None,
    measured: int | None = None,
    frequency: float | None = None,
) -> Start:
    """The first point of the branch of cycles born at a Hopf point (at ``value`` of the first
    parameter, of the equilibrium ``equilibrium``): two small cycles of the linearisation, of
    largest component ``amplitude`` (among the first ``measured``; default all) and 1.5 times
    that, corrected at fixed size along the line between them (which also sets the
    direction). ``frequency``: the Hopf pair's [rad/s] (default: the rightmost pair)."""
    p = np.array(base_vector, dtype=np.float64)
    p[index] = value
    x = np.asarray(equilibrium, dtype=np.float64)
    guess = cycle_from_hopf(system, p, x, 1.0, frequency=frequency)
    unit = (guess.state - x) / np.abs((guess.state - x)[:measured]).max()
    return start_from_guess(
        system,
        p,
        index,
        x + amplitude * unit,
        guess.period,
        value,
        second=(x + 1.5 * amplitude * unit, value),
        state_scale=state_scale,
        settings=settings,
    )


def hopf_cycle_slope(
    system: System,
    base_vector: ArrayLike,
    index: int,
    value: float,
    equilibrium: ArrayLike,
    settings: OrbitSettings,
    *,
    size: float,
    state_scale: ArrayLike | None = None,
    measured: int | None = None,
    frequency: float | None = None,
) -> float:
    """Which side of a Hopf point its cycles lie on: (the first parameter on the small cycle of
    largest component about ``size`` - at the Hopf point) / that component. Where the
    equilibrium loses its stability as the parameter rises, > 0 is a supercritical Hopf point
    (stable cycles beyond it), < 0 a subcritical one. A test of the type that needs no
    derivatives of the field beyond the Jacobian (the first Lyapunov coefficient needs three)."""
    start = start_from_hopf_point(
        system,
        base_vector,
        index,
        value,
        equilibrium,
        size,
        settings,
        state_scale=state_scale,
        measured=measured,
        frequency=frequency,
    )
    x = np.asarray(equilibrium, dtype=np.float64)
    corrected = start.corrected.z
    n = x.size
    amplitude = float(np.abs(corrected[:n][:measured] - x[:measured]).max())
    return (float(corrected[-1]) - value) / amplitude


def _is_fold(point: OrbitPoint) -> bool:
    return point.special is not None and point.special.kind == FOLD


def fold_curve_from_generalised_hopf(
    system: System,
    vector_at: VectorAt,
    index: int,
    values: Sequence[float],
    first_range: tuple[float, float],
    equilibrium: ArrayLike,
    settings: OrbitSettings,
    *,
    amplitude: float,
    state_scale: ArrayLike | None = None,
) -> Iterator[CurvePoint | Cusp | CurveTurn | GrazingMeeting | MultiplierCrossing | CurveEnd]:
    """The fold-of-cycles curve born at a generalised Hopf point, over ``values`` of the second
    parameter: ``values[0]`` a little past GH on its subcritical side, the rest going away from
    it. At ``values[0]`` the Hopf point is located in ``first_range`` (from ``equilibrium``),
    the small unstable cycles born there (of size ``amplitude``) are followed to their fold,
    and the fold is followed over the values (:func:`follow_point_curve`)."""
    p = vector_at(values[0])
    try:
        hopf = locate_hopf(system, p, index, first_range[0], first_range[1], equilibrium)
        start = start_from_hopf_point(
            system,
            p,
            index,
            hopf.value,
            hopf.state,
            amplitude,
            settings,
            state_scale=state_scale,
            frequency=hopf.frequency,
        )
        found, before = first_special(start, settings, _is_fold)
    except BogieError as exc:
        yield CurveEnd(f"no fold of cycles at {values[0]:.6g} beside the GH point: {exc}", 0)
        return
    yield from follow_point_curve(
        system, vector_at, index, values, found, before, settings, state_scale=state_scale
    )
