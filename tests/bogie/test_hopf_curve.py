"""The Hopf curve in two parameters by pseudo-arclength, against the Bautin normal form
(tests/bogie/systems.py): its Hopf curve b1 = 0 exactly, the generalised Hopf point where its
first Lyapunov coefficient 2 b2 / w changes sign, at b2 = 0; and a Hopf curve that turns back
in both parameters (a circle), followed round."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bogie.dynamics.equilibria import HopfPoint, first_lyapunov_coefficient, locate_hopf
from bogie.dynamics.hopf_curve import (
    DoubleHopf,
    GeneralisedHopf,
    HopfCurveEnd,
    HopfCurvePoint,
    follow_hopf_curve,
)
from bogie.errors import ConvergenceError
from tests.bogie.systems import BAUTIN, TWO_PAIRS

OMEGA = 2.0


def start(b2: float, circle: float = 0.0) -> tuple[np.ndarray, object]:
    p = np.array([0.0, b2, OMEGA, circle])
    low = -1.5 if circle else -1.0
    return p, locate_hopf(BAUTIN, p, 0, low, 0.0 if circle else 1.0, np.zeros(2))


def test_the_hopf_curve_of_the_bautin_form_and_its_generalised_hopf_point() -> None:
    p, hopf = start(-0.8)
    assert hopf.value == pytest.approx(0.0, abs=1e-9)
    l1 = lambda b2, point: first_lyapunov_coefficient(  # noqa: E731
        BAUTIN, [point.value, b2, OMEGA, 0.0], point.state
    )
    found = list(
        follow_hopf_curve(BAUTIN, p, 0, 1, hopf, (-1.0, 1.0), (-1.0, 1.0), toward=1.0, kind=l1)
    )
    points = [f for f in found if isinstance(f, HopfCurvePoint)]
    assert max(abs(f.hopf.value) for f in points) < 1e-9  # (b1 = 0 all along)
    assert all(f.hopf.frequency == pytest.approx(OMEGA, rel=1e-9) for f in points)
    assert points[-1].second == pytest.approx(1.0, abs=1e-12)  # (ended on the range's edge)
    for f in points:
        assert f.kind == pytest.approx(2 * f.second / OMEGA, abs=1e-4)
    (gh,) = [f for f in found if isinstance(f, GeneralisedHopf)]
    assert gh.second == pytest.approx(0.0, abs=1e-6) and gh.precision < 1e-6
    assert gh.hopf.value == pytest.approx(0.0, abs=1e-9)
    assert isinstance(found[-1], HopfCurveEnd) and "second" in found[-1].reason


def test_a_hopf_curve_that_turns_back_is_followed_round() -> None:
    """The circle b1^2 + b2^2 = 1 (c = 1): from b2 = -0.5 toward larger b2 it passes b2 = 1
    (a turn in the second parameter) and comes back on the upper half."""
    p, hopf = start(-0.5, circle=1.0)
    assert hopf.value == pytest.approx(-math.sqrt(0.75), abs=1e-8)
    found = list(
        follow_hopf_curve(
            BAUTIN, p, 0, 1, hopf, (-1.5, 1.5), (-1.5, 1.5), toward=1.0, max_points=60
        )
    )
    points = [f for f in found if isinstance(f, HopfCurvePoint)]
    radii = [math.hypot(f.hopf.value, f.second) for f in points]
    assert max(abs(r - 1.0) for r in radii) < 1e-9
    seconds = [f.second for f in points]
    assert max(seconds) == pytest.approx(1.0, abs=1e-3)  # (round the turn at b2 = 1)
    assert points[-1].hopf.value > 0.5  # (and on along the upper half)
    assert isinstance(found[-1], HopfCurveEnd)


def test_a_type_test_that_fails_ends_the_curve_saying_where() -> None:
    """A type function that cannot be evaluated beyond b2 = 0.3 (as the bogie's small cycle
    that does not converge) ends the curve there with its reason; the points before stay."""

    def kind(b2: float, point: object) -> float:
        if b2 > 0.3:
            raise ConvergenceError("Newton did not converge")
        return 2 * b2 / OMEGA

    p, hopf = start(-0.8)
    found = list(
        follow_hopf_curve(BAUTIN, p, 0, 1, hopf, (-1.0, 1.0), (-1.0, 1.0), toward=1.0, kind=kind)
    )
    end = found[-1]
    assert isinstance(end, HopfCurveEnd)
    assert end.reason.startswith("stopped after 0.")
    assert end.reason.endswith("Newton did not converge")
    points = [f for f in found if isinstance(f, HopfCurvePoint)]
    assert end.points == len(points) and 0.0 < points[-1].second <= 0.3  # (past GH)
    assert len([f for f in found if isinstance(f, GeneralisedHopf)]) == 1


def test_double_hopf_and_zero_hopf_points_are_located_along_the_curve() -> None:
    """TWO_PAIRS: along pair 1's Hopf curve mu = 0 its real mode crosses zero at q = 0.5 and
    its second pair (frequency 2.3) the axis at q = 1.5; beyond that the second pair lies
    further right, and the type test still reads pair 1 (l1 = -2 / 1), not it (-2 / 2.3)."""
    p = np.array([-0.5, 0.0])
    hopf = locate_hopf(TWO_PAIRS, p, 0, -0.5, 0.5, np.zeros(5))

    def l1(q: float, point: HopfPoint) -> float:
        return first_lyapunov_coefficient(
            TWO_PAIRS, [point.value, q], point.state, frequency=point.frequency
        )

    found = list(
        follow_hopf_curve(TWO_PAIRS, p, 0, 1, hopf, (-1.0, 1.0), (0.0, 2.0), toward=2.0, kind=l1)
    )
    points = [f for f in found if isinstance(f, HopfCurvePoint)]
    assert max(abs(f.hopf.value) for f in points) < 1e-9
    assert all(f.kind == pytest.approx(-2.0, rel=1e-4) for f in points)
    assert not [f for f in found if isinstance(f, GeneralisedHopf)]
    crossings = [f for f in found if isinstance(f, DoubleHopf)]
    assert [c.kind for c in crossings] == ["zero_hopf", "double_hopf"]
    for crossing, (q, omega) in zip(crossings, ((0.5, 0.0), (1.5, 2.3)), strict=True):
        assert crossing.second == pytest.approx(q, abs=1e-6) and crossing.precision < 1e-6
        assert crossing.other_frequency == pytest.approx(omega, abs=1e-6)
        assert crossing.hopf.frequency == pytest.approx(1.0, rel=1e-9)
    rightmost = first_lyapunov_coefficient(TWO_PAIRS, [0.0, 1.8], np.zeros(5))
    assert rightmost == pytest.approx(-2 / 2.3, rel=1e-4)
