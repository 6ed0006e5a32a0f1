"""The Hopf curve of an equilibrium in two parameters, continued by pseudo-arclength: the points
of the plane of a first parameter (the one :func:`bogie.dynamics.equilibria.locate_hopf`
varies: the speed) and a second where the critical complex pair of the Jacobian has zero real
part. The curve may turn back in either parameter. With a type function along it (the first
Lyapunov coefficient, or any test whose sign tells a subcritical Hopf point (> 0) from a
supercritical one), the points where its sign changes, the generalised Hopf points GH, are
located by bisection along the curve; so are the points where another eigenvalue crosses the
imaginary axis, double Hopf (a second pair) and zero-Hopf (a real eigenvalue) points, beyond
which the curve's pair is no longer the first to cross.

The continuation works in the plane scaled by the two ranges given (each maps to [0, 1]); the
critical pair is followed by continuity (the eigenvalue nearest the last point's). Generic:
any :class:`System` with a Jacobian.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.equilibria import HopfPoint, _spectrum, find_equilibrium
from bogie.dynamics.system import System
from bogie.errors import BogieError, ConvergenceError, InputError

Vector = NDArray[np.float64]
# The type function of a Hopf point: the second parameter's value and the Hopf point (in the
# first parameter) -> a number whose sign is the type (> 0 subcritical, < 0 supercritical).
HopfKind = Callable[[float, HopfPoint], float]
DIFFERENCE = 1e-6  # [scaled units] the step of the central differences of the growth rate
NEWTON_TOL = 1e-11  # [scaled units] a corrector's last step
MAX_NEWTON = 8
MAX_BISECTIONS = 60


@dataclass(frozen=True)
class HopfCurvePoint:
    """A point of the Hopf curve: the second parameter's value, the Hopf point there (its
    ``value`` the first parameter's), and the type function (None where none was asked)."""

    second: float
    hopf: HopfPoint
    kind: float | None = None


@dataclass(frozen=True)
class GeneralisedHopf:
    """Where the type of the Hopf point changes along the curve (a codimension-2 point GH),
    located to ``precision`` in the second parameter (the width of the last bracket) and
    ``first_precision`` in the first."""

    second: float
    hopf: HopfPoint
    precision: float
    first_precision: float


@dataclass(frozen=True)
class DoubleHopf:
    """Where another eigenvalue of the equilibrium crosses the imaginary axis on the Hopf curve
    (a codimension-2 point): ``kind`` "double_hopf" where it is a second complex pair (of
    frequency ``other_frequency`` [rad/s]), "zero_hopf" where it is a real eigenvalue (0).
    Beyond it the curve's pair is no longer the first to cross: the other one is. Located to
    ``precision`` in the second parameter and ``first_precision`` in the first."""

    kind: str
    second: float
    hopf: HopfPoint
    other_frequency: float
    precision: float
    first_precision: float


@dataclass(frozen=True)
class HopfCurveEnd:
    """Why the curve ended: it left the plane of the ranges, or the budget, or no step
    converged."""

    reason: str
    points: int


def follow_hopf_curve(
    system: System,
    base_vector: ArrayLike,
    first_index: int,
    second_index: int | Sequence[int],
    start: HopfPoint,
    first_range: tuple[float, float],
    second_range: tuple[float, float],
    *,
    toward: float,
    step: float = 0.02,
    max_step: float = 0.1,
    max_points: int = 400,
    kind: HopfKind | None = None,
    precision: float = 1e-7,
) -> Iterator[HopfCurvePoint | GeneralisedHopf | DoubleHopf | HopfCurveEnd]:
    """The Hopf curve through ``start`` (a Hopf point in the first parameter at the second's
    value in ``base_vector``), followed first toward the second parameter's value ``toward``,
    in steps of ``step`` (adapted up to ``max_step``) in the plane scaled by the ranges, until
    it leaves them (its last point then on the edge it crosses), after ``max_points`` points,
    or where no step converges; each point yielded as found, each generalised Hopf point
    (``kind`` given) and each :class:`DoubleHopf` before the point after it, a
    :class:`HopfCurveEnd` last. ``precision``: how closely they are located, in the scaled
    plane. ``second_index`` may name several entries
    of the parameter vector, a group moved together in proportion: the first takes the second
    parameter's value, the others keep their ratios to it in ``base_vector``."""
    lows = np.array([first_range[0], second_range[0]], dtype=np.float64)
    spans = np.array([first_range[1] - first_range[0], second_range[1] - second_range[0]])
    if not (np.all(np.isfinite(spans)) and np.all(spans > 0)):
        raise InputError(f"need finite ranges low < high; got {first_range}, {second_range}")
    if not 0 < step <= max_step:
        raise InputError(f"need 0 < step <= max_step; got step={step}, max_step={max_step}")
    base = np.array(base_vector, dtype=np.float64)
    group = [second_index] if isinstance(second_index, int) else list(second_index)
    if base[group[0]] == 0 and len(group) > 1:
        raise InputError("a group's first entry must not be zero: the others keep ratios to it")
    ratios = base[group] / base[group[0]] if len(group) > 1 else np.ones(1)
    state = np.array(start.state, dtype=np.float64)
    critical = start.eigenvalue  # (the pair followed: nearest the last point's in the plane)

    def vector(z: Vector) -> Vector:
        first, second = lows + z * spans
        p = base.copy()
        p[first_index] = first
        p[group] = second * ratios
        return p

    def spectrum(z: Vector) -> NDArray[np.complex128]:
        nonlocal state
        p = vector(z)
        state = find_equilibrium(system, p, state)
        return _spectrum(system, state, p)

    def critical_of(eigenvalues: NDArray[np.complex128]) -> complex:
        """The critical pair: the member with Im > 0 nearest the last point's (in the complex
        plane: two pairs may share a frequency, never a place)."""
        upper = eigenvalues[eigenvalues.imag > 0]
        if upper.size == 0:
            raise ConvergenceError("the critical pair became real: no Hopf point there")
        return complex(upper[np.argmin(np.abs(upper - critical))])

    def pair(z: Vector) -> complex:
        return critical_of(spectrum(z))

    def others(z: Vector) -> tuple[int, complex]:
        """How many eigenvalues besides the critical pair lie right of the imaginary axis at
        z, and the one nearest the axis (of a pair, the member with Im >= 0)."""
        eigenvalues = spectrum(z)
        paired = critical_of(eigenvalues)
        rest = [e for e in eigenvalues if min(abs(e - paired), abs(e - paired.conjugate())) > 0]
        if not rest:
            return 0, complex(-np.inf)
        nearest = min(rest, key=lambda e: abs(e.real))
        return sum(e.real > 0 for e in rest), complex(nearest.real, abs(nearest.imag))

    def gradient(z: Vector) -> Vector:
        found = np.empty(2)
        for k in range(2):
            dz = np.zeros(2)
            dz[k] = DIFFERENCE
            found[k] = (pair(z + dz).real - pair(z - dz).real) / (2 * DIFFERENCE)
        return found

    def corrected(guess: Vector, direction: Vector, through: Vector) -> Vector:
        """The point of the curve on the line through ``through`` normal to ``direction``
        (Newton from ``guess``)."""
        z = guess.copy()
        for _ in range(MAX_NEWTON):
            residual = np.array([pair(z).real, direction @ (z - through)])
            matrix = np.vstack([gradient(z), direction])
            change = np.linalg.solve(matrix, -residual)
            z = z + change
            if float(np.abs(change).max()) <= NEWTON_TOL:
                pair(z)  # (the state and the pair at the corrected point)
                return z
        raise ConvergenceError("the corrector did not converge")

    def hopf_at(z: Vector) -> tuple[float, HopfPoint, Vector]:
        """The second parameter's value at z, the Hopf point there and the growth rate's
        gradient (the curve's normal)."""
        nonlocal critical
        eigenvalue = pair(z)
        critical = eigenvalue
        first, second = lows + z * spans
        normal = gradient(z)
        crossing = normal[0] / spans[0]  # d Re(lambda) / d first
        hopf = HopfPoint(float(first), eigenvalue, abs(eigenvalue.imag), crossing, state.copy())
        return float(second), hopf, normal

    def measured(z: Vector) -> tuple[HopfCurvePoint, Vector]:
        """The point of the curve at z (its type tested), and the curve's normal there."""
        second, hopf, normal = hopf_at(z)
        return HopfCurvePoint(second, hopf, None if kind is None else kind(second, hopf)), normal

    def double_hopf(low: Vector, high: Vector) -> DoubleHopf:
        """Where another eigenvalue crosses the axis between low and high."""
        unstable = others(low)[0]
        low, high = _bracket(
            low, high, lambda z: 1.0 if others(z)[0] == unstable else -1.0, corrected, precision
        )
        eigenvalue = others(high)[1]
        second, hopf, _ = hopf_at(high)
        width = np.abs(high - low) * spans
        return DoubleHopf(
            "double_hopf" if eigenvalue.imag > 0 else "zero_hopf",
            second,
            hopf,
            eigenvalue.imag,
            float(width[1]),
            float(width[0]),
        )

    def generalised_hopf(low: Vector, high: Vector) -> GeneralisedHopf:
        """Where the type function changes sign between low and high."""

        def type_of(z: Vector) -> float:
            found = measured(z)[0].kind
            assert found is not None
            return found

        low, high = _bracket(low, high, type_of, corrected, precision)
        found = measured(high)[0]
        width = np.abs(high - low) * spans
        return GeneralisedHopf(found.second, found.hopf, float(width[1]), float(width[0]))

    def tangent(z: Vector, normal: Vector, previous: Vector | None) -> Vector:
        along = np.array([-normal[1], normal[0]]) / float(np.linalg.norm(normal))
        if previous is None:  # (first: toward the second parameter's value asked)
            sign = 1.0 if (toward - (lows[1] + z[1] * spans[1])) >= 0 else -1.0
            return along if along[1] * sign >= 0 else -along
        return along if along @ previous >= 0 else -along

    z = (np.array([start.value, base[group[0]]]) - lows) / spans
    current, normal = measured(z)
    unstable = others(z)[0]  # (eigenvalues besides the pair right of the axis)
    yield current
    direction = tangent(z, normal, None)
    h, points = step, 1
    while points < max_points:
        try:
            guess = z + h * direction
            new = corrected(guess, direction, guess)
        except (ConvergenceError, np.linalg.LinAlgError):
            h /= 2
            if h < step * 1e-3:
                yield HopfCurveEnd("no step of the continuation converged", points)
                return
            continue
        outside = _outside(new)
        if outside is not None:  # (its last point on the edge: the curve there)
            edge = np.zeros(2)
            edge[outside[0]] = 1.0
            across = z + (new - z) * (
                (outside[1] - z[outside[0]]) / (new[outside[0]] - z[outside[0]])
            )
            new = corrected(across, edge, across)
        try:
            beside = others(new)[0]
            if beside != unstable:
                yield double_hopf(z, new)
            following, normal = measured(new)
            if kind is not None and current.kind is not None and following.kind is not None:
                if (current.kind > 0) != (following.kind > 0):
                    yield generalised_hopf(z, new)
        except BogieError as exc:  # (a type test or a bisection that failed: the curve ends)
            yield HopfCurveEnd(f"stopped after {current.second:.6g}: {exc}", points)
            return
        yield following
        points += 1
        if outside is not None:
            parameter = "second" if outside[0] == 1 else "first"
            yield HopfCurveEnd(f"left the range of the {parameter} parameter", points)
            return
        direction = tangent(new, normal, direction)
        z, current, unstable = new, following, beside
        h = min(h * 1.3, max_step)
    yield HopfCurveEnd("the budget of points", points)


def _outside(z: Vector) -> tuple[int, float] | None:
    """The coordinate of z outside [0, 1] and the edge it crossed (None: inside)."""
    for k in (1, 0):
        if z[k] < 0.0:
            return k, 0.0
        if z[k] > 1.0:
            return k, 1.0
    return None


def _bracket(
    low: Vector,
    high: Vector,
    test: Callable[[Vector], float],
    corrected: Callable[[Vector, Vector, Vector], Vector],
    precision: float,
) -> tuple[Vector, Vector]:
    """Two points of the curve within ``precision`` of each other between which ``test``
    changes sign, from two where it does: the chord halved, its middle corrected onto the
    curve, the half whose ends differ kept."""
    positive = test(low) > 0
    for _ in range(MAX_BISECTIONS):
        if float(np.abs(high - low).max()) <= precision:
            break
        middle = 0.5 * (low + high)
        z = corrected(middle, high - low, middle)
        if (test(z) > 0) == positive:
            low = z
        else:
            high = z
    return low, high
