"""Curves of special points of periodic orbits in two parameters
(:mod:`bogie.dynamics.point_curves`) against systems whose curves are known exactly: the
fold-of-cycles curve born at the Bautin normal form's generalised Hopf point, a symmetric
normal form's pitchfork curve, the grazing curves of two oscillators between stops, a
period-doubling curve, a fold curve that ends at a cusp, one that meets a grazing curve, fold
curves that lose their symmetry (fold-pitchfork) or double their period (fold-flip), and a
pitchfork curve that turns back."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bogie.dynamics.branching import BranchStart, follow_tree
from bogie.dynamics.equilibria import HopfPoint, first_lyapunov_coefficient, locate_hopf
from bogie.dynamics.events import FOLD, GRAZING, PERIOD_DOUBLING, SYMMETRY_BREAKING
from bogie.dynamics.hopf_curve import GeneralisedHopf, HopfCurvePoint, follow_hopf_curve
from bogie.dynamics.orbits import OrbitPoint, OrbitSettings
from bogie.dynamics.periodic import continue_orbits, start_from_guess
from bogie.dynamics.point_curves import (
    CurveEnd,
    CurvePoint,
    CurveTurn,
    Cusp,
    GrazingMeeting,
    MultiplierCrossing,
    first_special,
    fold_curve_from_generalised_hopf,
    follow_point_curve,
    hopf_cycle_slope,
    same_point,
)
from tests.bogie.systems import (
    BAUTIN,
    BAUTIN_STOPS,
    BAUTIN_TWIST,
    BAUTIN_Z,
    CASCADE,
    CUSP,
    GRAZER,
    STRIKER,
    SYMMETRY_BREAKER,
)

OMEGA = 2.0


def _curve(items: list[CurvePoint | CurveEnd]) -> list[CurvePoint]:
    assert isinstance(items[-1], CurveEnd) and items[-1].reason == "reached the last value"
    points = [item for item in items if isinstance(item, CurvePoint)]
    assert items[-1].points == len(points)
    return points


def _bautin(b2: float) -> np.ndarray:
    return np.array([0.0, b2, OMEGA, 0.0])


@pytest.mark.parametrize("test", ["first Lyapunov coefficient", "cycle direction"])
def test_the_fold_curve_born_at_the_bautin_generalised_hopf_point(test: str) -> None:
    """The Bautin form's cycles r^2 = s solve b1 + b2 s - s^2 = 0: for b2 > 0 (subcritical) the
    unstable ones born at the Hopf point turn back at the fold b1 = -b2^2 / 4, of period
    2 pi / w, born at GH (b2 = 0). GH is located by either type test, the fold curve is
    switched to there and followed away from it."""
    settings = OrbitSettings(mu_min=-1.0, mu_max=1.0, ds=0.02, ds_max=0.1)
    tight = OrbitSettings(rtol=1e-12, atol=1e-14, newton_tol=1e-12)
    size = 0.01

    def kind(b2: float, hopf: HopfPoint) -> float:
        if test == "first Lyapunov coefficient":
            return first_lyapunov_coefficient(BAUTIN, [hopf.value, b2, OMEGA, 0.0], hopf.state)
        # (a subcritical Hopf point's cycles lie below it: the sign turned)
        return -hopf_cycle_slope(BAUTIN, _bautin(b2), 0, hopf.value, hopf.state, tight, size=size)

    hopf = locate_hopf(BAUTIN, _bautin(-0.4), 0, -1.0, 1.0, np.zeros(2))
    found = list(
        follow_hopf_curve(
            BAUTIN, _bautin(-0.4), 0, 1, hopf, (-1.0, 1.0), (-0.4, 0.6), toward=1.0, kind=kind
        )
    )
    (gh,) = [f for f in found if isinstance(f, GeneralisedHopf)]
    # On a cycle of radius r the rate is b1 = -b2 r^2 + r^4: the cycle's side changes at
    # b2 = r^2, the size the cycle test measures at (l1 at its limit r = 0).
    assert gh.second == pytest.approx(0.0 if test.startswith("first") else size**2, abs=1e-6)
    after = [f for f in found if isinstance(f, HopfCurvePoint) and f.second > gh.second]
    assert after and all(f.kind is not None and f.kind > 0 for f in after)  # (subcritical)
    values = [gh.second + b2 for b2 in np.linspace(0.05, 0.5, 10)]
    points = _curve(
        list(
            fold_curve_from_generalised_hopf(
                BAUTIN, _bautin, 0, values, (-0.5, 0.5), np.zeros(2), settings, amplitude=0.01
            )
        )
    )
    assert [p.second for p in points] == values
    for p in points:
        assert p.point.value == pytest.approx(-(p.second**2) / 4, abs=1e-8)
        assert p.point.period == pytest.approx(math.pi, rel=1e-9)
        assert p.point.special is not None and p.point.special.kind == FOLD
        assert p.point.special.turn == "minimum"
        assert p.point.special.precision < 1e-7


def test_the_pitchfork_curve_of_a_symmetric_normal_form() -> None:
    """SYMMETRY_BREAKER with q: its centred cycle breaks its symmetry exactly on mu = q^2 / 2,
    located on the half-period map at each q."""
    settings = OrbitSettings(ds=0.02, ds_max=0.1, mu_min=-1.0, mu_max=2.0)
    start = start_from_guess(
        SYMMETRY_BREAKER,
        [-0.3, 0.5],
        0,
        [1.0, 0.0, 0.0],
        2 * math.pi,
        -0.3,
        state_scale=1.0,
        settings=settings,
    )
    found, before = first_special(
        start, settings, lambda p: p.special is not None and p.special.kind == SYMMETRY_BREAKING
    )
    assert found.symmetric and found.value == pytest.approx(0.125, abs=1e-8)
    values = list(np.linspace(0.5, 1.5, 11))
    points = _curve(
        list(
            follow_point_curve(
                SYMMETRY_BREAKER,
                lambda q: np.array([0.0, q]),
                0,
                values,
                found,
                before,
                settings,
                state_scale=1.0,
            )
        )
    )
    for p in points:
        assert p.point.value == pytest.approx(p.second**2 / 2, abs=1e-8)
        assert p.point.special is not None and p.point.special.kind == SYMMETRY_BREAKING
        assert p.point.symmetric


def _grazing(strike: int):  # type: ignore[no-untyped-def]
    def accept(point: OrbitPoint) -> bool:
        special = point.special
        return special is not None and special.kind == GRAZING and special.strike == strike

    return accept


def test_the_grazing_curve_of_a_cycle_between_stops() -> None:
    """GRAZER's cycle of radius sqrt(mu) grazes the stops at |x| = eta exactly at mu = eta^2."""
    settings = OrbitSettings(ds=0.02, ds_max=0.05, max_points=60, mu_max=1.0)
    guess = np.array([0.4, 0.0])
    start = start_from_guess(
        GRAZER,
        [0.16, 400.0, 0.5],
        0,
        guess,
        2 * math.pi,
        0.16,
        second=(guess, 0.17),
        state_scale=1.0,
        settings=settings,
    )
    found, before = first_special(start, settings, _grazing(1))
    values = list(np.linspace(0.5, 0.8, 7))
    points = _curve(
        list(
            follow_point_curve(
                GRAZER,
                lambda eta: np.array([0.0, 400.0, eta]),
                0,
                values,
                found,
                before,
                settings,
                state_scale=1.0,
            )
        )
    )
    for p in points:
        assert p.point.value == pytest.approx(p.second**2, abs=1e-9)
        assert abs(p.point.switching_extrema[0, 0]) < 1e-9  # (it touches the stops)


def test_the_grazing_curves_of_an_impact_oscillator_strike_by_strike() -> None:
    """STRIKER's free response mu (cos t + b cos 2t) reaches the upper stop first, at
    mu = 1 / (1 + b) exactly: that strike's grazing curve over b. Its second strike (the lower
    stop, grazing while the first is deep) has a curve of its own, followed as strike 2: the
    one-parameter continuation at the next b finds it where the curve does."""
    K, GAMMA = 20.0, 1.0
    settings = OrbitSettings(ds=0.02, ds_max=0.05, max_points=60, mu_max=1.6, special_tol=1e-9)

    def at(b: float) -> np.ndarray:
        return np.array([0.0, K, GAMMA, b])

    def first_two(b: float) -> list[OrbitPoint]:
        guess = np.array([1.0, 0.0, 0.7 * (1 + b), 0.0])
        points = continue_orbits(
            STRIKER,
            at(b),
            0,
            guess,
            2 * math.pi,
            0.7,
            second=(guess * [1, 1, 0.71 / 0.7, 1], 0.71),
            state_scale=1.0,
            settings=settings,
        )
        return list(points)

    points = first_two(0.2)
    values = [0.2, 0.18, 0.16, 0.14, 0.12]
    for strike in (1, 2):
        index = next(k for k, p in enumerate(points) if _grazing(strike)(p))
        found = points[index]
        before = next(p for p in reversed(points[:index]) if p.special is None)
        curve = _curve(
            list(
                follow_point_curve(STRIKER, at, 0, values, found, before, settings, state_scale=1.0)
            )
        )
        for p in curve:
            assert p.point.special is not None and same_point(p.point.special, found.special)  # type: ignore[arg-type]
            if strike == 1:
                assert p.point.value == pytest.approx(1 / (1 + p.second), abs=1e-9)
        if strike == 2:
            (again,) = [p for p in first_two(values[1]) if _grazing(2)(p)]
            assert curve[1].point.value == pytest.approx(again.value, abs=1e-8)


def test_a_period_doubling_curve() -> None:
    """CASCADE's doubled orbit (period 4 pi) doubles again exactly at mu = mu2: that point
    followed over mu2."""
    settings = OrbitSettings(ds=0.02, ds_max=0.05, max_points=200, mu_max=0.5)
    start = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    first = start_from_guess(
        CASCADE,
        [-0.1, 0.2, 0.45],
        0,
        start,
        2 * math.pi,
        -0.1,
        second=(start, -0.09),
        state_scale=1.0,
        settings=settings,
    )
    found = before = None
    previous: OrbitPoint | None = None
    for record in follow_tree(first, settings, switch="PD"):
        if isinstance(record, BranchStart) or not isinstance(record, OrbitPoint):
            continue
        special = record.special
        if special is not None and special.kind == PERIOD_DOUBLING and record.branch > 0:
            found, before = record, previous
            break
        if special is None:
            previous = record
    assert found is not None and before is not None
    assert found.period == pytest.approx(4 * math.pi, rel=1e-9)
    values = [0.2, 0.22, 0.24, 0.26, 0.28]
    points = _curve(
        list(
            follow_point_curve(
                CASCADE,
                lambda mu2: np.array([0.0, mu2, 0.45]),
                0,
                values,
                found,
                before,
                settings,
                state_scale=1.0,
            )
        )
    )
    for p in points:
        assert p.point.value == pytest.approx(p.second, abs=1e-8)
        assert p.point.period == pytest.approx(4 * math.pi, rel=1e-9)


def test_a_fold_curve_that_runs_into_a_cusp_locates_it() -> None:
    """CUSP's fold of cycles at the maximum b1 = 2 (b2 / 3)^(3/2) meets the one at the minimum
    (its negative) at the cusp b1 = b2 = 0: followed from b2 = 0.3 toward -0.1, the curve is
    exact while it lasts, is lost at the cusp, and says where it is."""
    settings = OrbitSettings(ds=0.02, ds_max=0.1, mu_min=-1.0, mu_max=1.0)
    start = start_from_guess(
        CUSP, [0.0, 0.3], 0, [1.0, 0.0], 2 * math.pi, 0.0, state_scale=1.0, settings=settings
    )
    found, before = first_special(
        start, settings, lambda p: p.special is not None and p.special.turn == "maximum"
    )
    items = list(
        follow_point_curve(
            CUSP,
            lambda b2: np.array([0.0, b2]),
            0,
            list(np.linspace(0.3, -0.1, 9)),
            found,
            before,
            settings,
            state_scale=1.0,
        )
    )
    points = [item for item in items if isinstance(item, CurvePoint)]
    assert [round(p.second, 6) for p in points] == [0.3, 0.25, 0.2, 0.15, 0.1, 0.05]
    for p in points:
        assert p.point.value == pytest.approx(2 * (p.second / 3) ** 1.5, abs=1e-8)
    cusp, end = items[-2:]
    assert isinstance(cusp, Cusp) and isinstance(end, CurveEnd)
    assert end.reason.startswith("lost after the second parameter = 0.05")
    assert abs(cusp.second) < 1e-5 and cusp.precision < 1e-5
    assert abs(cusp.first) < 1e-7


def test_a_fold_curve_that_reaches_a_stop_locates_the_grazing_fold() -> None:
    """BAUTIN_STOPS (soft stops at |x| = 1/2): the fold b1 = -b2^2 / 4 has its cycle of
    radius (b2 / 2)^(1/2) clear of the stops until b2 = 2 eta^2 = 0.5, where the fold curve
    meets the grazing curve b1 = -b2 eta^2 + eta^4 (tangentially): the grazing-fold point
    (0.5, -1/16). (Stiff stops give the same point, slowly: the orbits that graze there cost
    the integrator many crossings.)"""
    eta, stiffness = 0.5, 5.0
    settings = OrbitSettings(ds=0.02, ds_max=0.05, mu_min=-1.0, mu_max=1.0)
    b1, b2 = -0.01, 0.3
    radius = math.sqrt((b2 - math.sqrt(b2 * b2 + 4 * b1)) / 2)  # (the unstable cycle there)
    start = start_from_guess(
        BAUTIN_STOPS,
        [b1, b2, eta, stiffness],
        0,
        [radius, 0.0],
        math.pi,
        b1,
        second=(np.array([1.05 * radius, 0.0]), b1),
        state_scale=1.0,
        settings=settings,
    )
    found, before = first_special(
        start, settings, lambda p: p.special is not None and p.special.turn == "minimum"
    )
    items = list(
        follow_point_curve(
            BAUTIN_STOPS,
            lambda b2: np.array([0.0, b2, eta, stiffness]),
            0,
            list(np.linspace(0.3, 0.7, 9)),
            found,
            before,
            settings,
            state_scale=1.0,
        )
    )
    (meeting,) = [item for item in items if isinstance(item, GrazingMeeting)]
    assert meeting.kind == "grazing_fold" and meeting.switching_function == 0
    assert meeting.second == pytest.approx(0.5, abs=meeting.precision)
    assert meeting.precision < 1e-3
    assert meeting.first == pytest.approx(-(eta**4), abs=1e-3)
    points = _curve(items)
    for p in points:
        if p.second < 0.5:
            assert p.point.value == pytest.approx(-(p.second**2) / 4, abs=1e-8)
    # (between the points on either side of it)
    at = items.index(meeting)
    previous, following = items[at - 1], items[at + 1]
    assert isinstance(previous, CurvePoint) and isinstance(following, CurvePoint)
    assert previous.second <= meeting.second + meeting.precision <= following.second


def _bautin_z(b2: float) -> np.ndarray:
    return np.array([0.0, b2, 1.0, 0.5])  # (w = 1, c = 1/2)


BAUTIN_Z_SETTINGS = OrbitSettings(ds=0.01, ds_max=0.05, mu_min=-1.0, mu_max=1.0, rtol=1e-11)


def _bautin_z_cycles(  # type: ignore[no-untyped-def]
    s: float, toward: float, *, bump: bool = False, c: float = 0.5
):
    """BAUTIN_Z's branch of cycles r^2 = s at b2 = 0.6 (b1 = s^2 - b2 s), going toward the
    cycle r^2 = ``toward``."""
    return start_from_guess(
        BAUTIN_Z,
        [s * s - 0.6 * s, 0.6, 1.0, c, 1.0 if bump else 0.0],
        0,
        [math.sqrt(s), 0.0, 0.0],
        2 * math.pi,
        s * s - 0.6 * s,
        second=(np.array([math.sqrt(toward), 0.0, 0.0]), toward**2 - 0.6 * toward),
        state_scale=1.0,
        settings=BAUTIN_Z_SETTINGS,
    )


def test_a_fold_curve_that_loses_its_symmetry_locates_the_fold_pitchfork() -> None:
    """BAUTIN_Z (w = 1, c = 1/2): the fold of cycles b1 = -b2^2 / 4 (s = r^2 = b2 / 2, period
    2 pi) is symmetric, and z's multiplier on the half-period map there, -exp(pi (b2 / 2 -
    c)), passes -1 at b2 = 2 c = 1: the fold-symmetry-breaking point (fold-pitchfork) at
    (b1, b2) = (-1/4, 1), found once, between the values, with its multiplier at -1."""
    settings = BAUTIN_Z_SETTINGS
    start = _bautin_z_cycles(0.4, toward=0.38)  # (the fold's cycle: s = 0.3)
    found, before = first_special(
        start, settings, lambda p: p.special is not None and p.special.kind == FOLD
    )
    assert found.symmetric and found.value == pytest.approx(-0.09, abs=1e-8)
    values = list(np.linspace(0.6, 1.4, 9))
    items = list(
        follow_point_curve(BAUTIN_Z, _bautin_z, 0, values, found, before, settings, state_scale=1.0)
    )
    points = _curve(items)
    for p in points:
        assert p.point.value == pytest.approx(-(p.second**2) / 4, abs=1e-8)
    (crossing,) = [item for item in items if isinstance(item, MultiplierCrossing)]
    assert crossing.kind == "fold_symmetry_breaking"
    assert abs(crossing.second - 1.0) <= crossing.precision < 1e-5
    assert crossing.first == pytest.approx(-0.25, abs=1e-5)
    assert crossing.multiplier.real == pytest.approx(-1.0, abs=1e-4)
    assert items.index(crossing) == 4  # (after the point at b2 = 0.9, before 1.0's)


def test_a_pitchfork_curve_that_meets_a_fold_locates_the_fold_pitchfork() -> None:
    """The other curve through that point: BAUTIN_Z's symmetry breaks on the cycles s = c,
    b1 = c^2 - b2 c; their radial multiplier on the half-period map, exp(2 pi s (b2 - 2 s)),
    passes +1 at b2 = 2 c = 1, where the curve touches the fold's: fold_symmetry_breaking
    again, at (-1/4, 1)."""
    settings = BAUTIN_Z_SETTINGS
    start = _bautin_z_cycles(0.4, toward=0.42)  # (the symmetry breaks at s = c = 0.5)
    found, before = first_special(
        start, settings, lambda p: p.special is not None and p.special.kind == SYMMETRY_BREAKING
    )
    assert found.value == pytest.approx(0.25 - 0.3, abs=1e-8)
    values = list(np.linspace(0.6, 1.4, 9))
    items = list(
        follow_point_curve(BAUTIN_Z, _bautin_z, 0, values, found, before, settings, state_scale=1.0)
    )
    for p in _curve(items):  # (past the fold-pitchfork, to its stated precision, 1e-7)
        assert p.point.value == pytest.approx(0.25 - 0.5 * p.second, abs=1e-7)
    (crossing,) = [item for item in items if isinstance(item, MultiplierCrossing)]
    assert crossing.kind == "fold_symmetry_breaking"
    assert abs(crossing.second - 1.0) <= crossing.precision < 1e-5
    assert crossing.multiplier.real == pytest.approx(1.0, abs=1e-4)


def test_a_pitchfork_curve_that_turns_back_goes_on_from_the_other_pitchfork() -> None:
    """BAUTIN_Z with the bump (b2 = 0.6, w = 1): the symmetry breaks on the cycles s (b1 =
    s^2 - b2 s) where 4 s (1 - s) = c, s = (1 -+ (1 - c)^(1/2)) / 2: over c the curve turns back
    at c = 1 (s = 1/2, b1 = 0.25 - 0.3), where the two pitchforks meet. Followed from the inner
    one at c = 0.8 toward 1.1, it turns at c = 1 (the turn located, its gap closing as the
    square root: the estimate is exact), and goes on from the outer one back to c = 0.8, exact
    all along."""
    settings = BAUTIN_Z_SETTINGS
    start = _bautin_z_cycles(0.2, toward=0.22, bump=True, c=0.8)
    found, before = first_special(
        start, settings, lambda p: p.special is not None and p.special.kind == SYMMETRY_BREAKING
    )
    inner = (1 - math.sqrt(0.2)) / 2
    assert found.value == pytest.approx(inner**2 - 0.6 * inner, abs=1e-8)
    values = list(np.linspace(0.8, 1.1, 7))
    items = list(
        follow_point_curve(
            BAUTIN_Z,
            lambda c: np.array([0.0, 0.6, 1.0, c, 1.0]),
            0,
            values,
            found,
            before,
            settings,
            state_scale=1.0,
        )
    )
    (turn,) = [item for item in items if isinstance(item, CurveTurn)]
    assert abs(turn.second - 1.0) <= turn.precision < 0.01
    assert turn.first == pytest.approx(0.25 - 0.3, abs=1e-6)
    points = [item for item in items if isinstance(item, CurvePoint)]
    at = items.index(turn)
    ahead = [p for p in points if items.index(p) < at]
    back = [p for p in points if items.index(p) > at]
    assert [round(p.second, 6) for p in ahead] == [0.8, 0.85, 0.9, 0.95]
    # (back from the outer pitchfork where the last halving reached, 1 - 0.05 / 8)
    assert [round(p.second, 6) for p in back] == [0.99375, 0.95, 0.9, 0.85, 0.8]
    # On the way the inner pitchfork passes the branch's fold (s = b2 / 2 = 0.3, c = 0.84): a
    # fold-pitchfork, seen from the pitchfork's curve.
    (crossing,) = [item for item in items if isinstance(item, MultiplierCrossing)]
    assert crossing.kind == "fold_symmetry_breaking"
    assert abs(crossing.second - 0.84) <= crossing.precision < 1e-5
    for p, side in [(p, -1) for p in ahead] + [(p, 1) for p in back]:
        s = (1 + side * math.sqrt(max(1 - p.second, 0.0))) / 2
        assert p.point.value == pytest.approx(s * s - 0.6 * s, abs=1e-7)
    end = items[-1]
    assert isinstance(end, CurveEnd)
    assert end.reason == "turned back at the second parameter = 1, then reached the last value"
    assert end.points == len(points) == 9


def test_a_fold_curve_whose_cycle_doubles_its_period_locates_the_fold_flip() -> None:
    """BAUTIN_TWIST (w = 1, c = 1/2; no symmetry): the fold of cycles b1 = -b2^2 / 4 (s =
    b2 / 2, period 2 pi), whose twisted plane's multiplier -exp(2 pi (b2 / 2 - c)) passes -1
    at b2 = 2 c = 1: the fold-period-doubling point (fold-flip) at (-1/4, 1)."""
    settings = BAUTIN_Z_SETTINGS
    s = 0.4
    start = start_from_guess(
        BAUTIN_TWIST,
        [s * s - 0.6 * s, 0.6, 1.0, 0.5],
        0,
        [math.sqrt(s), 0.0, 0.0, 0.0],
        2 * math.pi,
        s * s - 0.6 * s,
        second=(np.array([math.sqrt(0.38), 0.0, 0.0, 0.0]), 0.38**2 - 0.6 * 0.38),
        state_scale=1.0,
        settings=settings,
    )
    found, before = first_special(
        start, settings, lambda p: p.special is not None and p.special.kind == FOLD
    )
    assert not found.symmetric and found.value == pytest.approx(-0.09, abs=1e-8)
    items = list(
        follow_point_curve(
            BAUTIN_TWIST,
            lambda b2: np.array([0.0, b2, 1.0, 0.5]),
            0,
            list(np.linspace(0.6, 1.4, 9)),
            found,
            before,
            settings,
            state_scale=1.0,
        )
    )
    for p in _curve(items):
        assert p.point.value == pytest.approx(-(p.second**2) / 4, abs=1e-8)
    (crossing,) = [item for item in items if isinstance(item, MultiplierCrossing)]
    assert crossing.kind == "fold_period_doubling"
    assert abs(crossing.second - 1.0) <= crossing.precision < 1e-5
    assert crossing.multiplier.real == pytest.approx(-1.0, abs=1e-4)
