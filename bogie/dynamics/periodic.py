"""Periodic orbits of any system and their continuation in a parameter: shooting on the full or,
for symmetric cycles, the half-period map (:mod:`bogie.dynamics.shooting`), pseudo-arclength
continuation with step control, Floquet multipliers, and special points located and typed as
data (:class:`SpecialPoint`): folds, symmetry-breaking pitchforks, period doublings,
Neimark-Sacker points, branch points and grazing of the system's switching surfaces.

Each special point is located between two points of the branch where its test function changes
sign, by the Illinois (modified secant) method on the fraction ``s`` of the chord between them;
each trial point is corrected on the hyperplane through it orthogonal to the chord, so the
search stays on the branch. Test functions, continuous along a branch:

- fold: the parameter component of the branch tangent;
- symmetry breaking (half-period map only): ``prod (h_i + 1)`` over the non-trivial multipliers
  of H, which changes sign exactly where a real one passes -1 (conjugate pairs give
  ``|h + 1|^2 > 0``). A pair of H through +-i would double the full period, but for a symmetric
  cycle that is a codimension-two event (Swift & Wiesenfeld 1984): its period doublings happen
  on the asymmetric branches born at these points;
- period doubling (full period): ``prod (m_i + 1)``; branch point: ``prod (m_i - 1)`` where the
  branch does not fold (a fold passes a multiplier through +1 too);
- Neimark-Sacker: ``|m| - 1`` of the complex pair nearest the unit circle, where the number of
  complex multipliers outside it changes;
- grazing: the value of each local extremum of each switching function over the orbit, every
  strike (:class:`Strike`), not only the largest: the orbit starts or stops touching that
  surface there where one is zero. A strike is followed from one point of the branch to the
  next by phase (each the other's nearest local extremum of its kind); one born or dying in a
  step (with a neighbouring extremum of the other kind) has no partner and no test there, and
  where the global extremum changes sign without a matched strike doing so, the global
  extremum is the test. Strikes of equal values (mirror images on a symmetric orbit) graze
  together and are located once. Where no other strike of that switching function is beyond
  the surface the search runs on the smooth system held on the piece where the orbit does not
  touch it; otherwise (a second strike grazing while another is deep) on the piecewise system.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.integration import Crossings, DeprecatedPeaks, Section, Trajectory
from bogie.dynamics.shooting import (
    CORRECTORS,
    Corrected,
    Shooting,
    Vector,
    nontrivial,
    null_tangent,
)
from bogie.dynamics.system import System
from bogie.errors import ConvergenceError, InputError

FOLD = "fold"
SYMMETRY_BREAKING = "symmetry_breaking"
PERIOD_DOUBLING = "period_doubling"
NEIMARK_SACKER = "neimark_sacker"
BRANCH_POINT = "branch_point"
GRAZING = "grazing"
SPECIAL_KINDS = (FOLD, SYMMETRY_BREAKING, PERIOD_DOUBLING, NEIMARK_SACKER, BRANCH_POINT, GRAZING)
SYMMETRY_MODES = ("auto", "off")


@dataclass(frozen=True)
class OrbitSettings:
    """Validated settings of the corrector and the continuation.

    ``symmetry``: ``"auto"`` continues a cycle with the system's spatio-temporal symmetry on the
    half-period map, ``"off"`` always on the full period. ``corrector``: see
    :meth:`bogie.dynamics.shooting.Shooting.correct`. ``special_tol``: the parameter accuracy
    to which special points are located.
    """

    rtol: float = 1e-10
    atol: float = 1e-13
    method: str = "DOP853"
    newton_tol: float = 1e-9  # on the scaled step
    max_newton: int = 12  # iterations of the corrector per point
    corrector: str = "chord"
    symmetry: str = "auto"
    ds: float = 0.05  # first arclength step, scaled unknowns
    ds_min: float = 1e-5
    ds_max: float = 0.5
    max_points: int = 200
    mu_min: float = -math.inf
    mu_max: float = math.inf
    special_tol: float = 1e-7
    samples_per_orbit: int = 200
    locate_grazing: bool = True  # grazing points of the switching surfaces (an added cost)

    def __post_init__(self) -> None:
        if not (0 < self.ds_min <= self.ds <= self.ds_max):
            raise InputError(
                f"need ds_max >= ds >= ds_min > 0; got ds={self.ds}, ds_min={self.ds_min}, "
                f"ds_max={self.ds_max}"
            )
        if self.max_points < 1 or self.max_newton < 1:
            raise InputError("max_points and max_newton must be >= 1")
        if not self.mu_min < self.mu_max:
            raise InputError(f"need mu_min < mu_max; got {self.mu_min}, {self.mu_max}")
        for name in ("rtol", "atol", "newton_tol", "special_tol"):
            if not getattr(self, name) > 0:
                raise InputError(f"{name} must be > 0")
        if self.corrector not in CORRECTORS:
            raise InputError(f"corrector must be one of {CORRECTORS}; got {self.corrector!r}")
        if self.symmetry not in SYMMETRY_MODES:
            raise InputError(f"symmetry must be one of {SYMMETRY_MODES}; got {self.symmetry!r}")
        if self.samples_per_orbit < 8:
            raise InputError(f"samples_per_orbit must be >= 8; got {self.samples_per_orbit}")


@dataclass(frozen=True)
class SpecialPoint:
    """What makes an orbit special, and how well that is known.

    ``kind``: one of :data:`SPECIAL_KINDS`. ``precision``: the width of the parameter interval
    known to contain it (the last bracket of the search). ``located_by``: the test function and
    method, or why it was not refined (``refined`` False: then the orbit is the nearer end of
    the bracket). ``stable_before``/``stable_after``: stability of the branch on either side,
    in branch order. ``turn``: for folds, whether the parameter has a ``"minimum"`` or a
    ``"maximum"`` there. ``switching_function``/``extremum``: for grazing, which switching
    function reaches zero and whether at a ``"max"`` or a ``"min"`` over the orbit;
    ``switching_name``, ``strike``, ``phase`` and ``side``: that local extremum's
    :class:`Strike` (its function's name, its ordinal, phase and side) on the located orbit.
    """

    kind: str
    precision: float
    located_by: str
    refined: bool
    stable_before: bool
    stable_after: bool
    turn: str | None = None
    switching_function: int | None = None
    extremum: str | None = None
    switching_name: str | None = None
    strike: int | None = None
    phase: float | None = None
    side: int | None = None

    def as_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "precision": self.precision,
            "located_by": self.located_by,
            "refined": self.refined,
            "stable_before": self.stable_before,
            "stable_after": self.stable_after,
            "turn": self.turn,
            "switching_function": self.switching_function,
            "extremum": self.extremum,
            "switching_name": self.switching_name,
            "strike": self.strike,
            "phase": self.phase,
            "side": self.side,
        }


@dataclass(frozen=True)
class Strike:
    """One local extremum of a switching function over an orbit: a ``"max"`` (the orbit
    approaches the surface from below: a strike where it is positive) or a ``"min"``.

    ``phase``: its time after the orbit's state ``x0`` over the period, in [0, 1); ``value``:
    the switching function there (refined where near zero). ``ordinal``: 1 for the deepest of
    its kind (the largest max, the smallest min; of equal ones, mirror images on a symmetric
    orbit, the earliest), then 2, 3, ... in time order after it; on a symmetric orbit (the
    half-period map) a strike's mirror image half a period later has its ordinal (and the
    other side). ``side``: the sign (+1, -1)
    at it of the state component the system names for that switching function
    (:attr:`System.switch_sides`), 0 where it names none.
    """

    switching_function: int
    extremum: str
    phase: float
    value: float
    ordinal: int
    side: int

    def as_dict(self) -> dict[str, Any]:
        return {"switching_function": self.switching_function, "extremum": self.extremum,
                "phase": self.phase, "value": self.value, "ordinal": self.ordinal,
                "side": self.side}  # fmt: skip


@dataclass(frozen=True)
class OrbitPoint(DeprecatedPeaks):
    """A periodic orbit on a branch.

    ``multipliers`` are the full orbit's Floquet multipliers, by decreasing modulus; on the
    half-period map (``symmetric``) ``half_multipliers`` are those of H, and the full ones their
    squares. ``amplitudes`` (n,): max ``|x_i|`` over the orbit; ``orbit`` (m, n): samples over one
    period; ``crossings``: the orbit's crossings of the continuation's section over one period
    (empty without one); ``switching_extrema`` (n_switches, 2): the largest and smallest value
    of each switching function over the orbit; ``switching_strikes``: every local extremum of
    each (:class:`Strike`, by function, kind and phase). ``special`` marks a located special
    point.
    """

    value: float  # the parameter
    state: NDArray[np.float64]  # x0, a point of the orbit
    period: float
    multipliers: NDArray[np.complex128]
    half_multipliers: NDArray[np.complex128] | None
    trivial_multiplier_error: float  # distance of the multiplier nearest 1 to 1
    stable: bool
    amplitudes: NDArray[np.float64]
    orbit: NDArray[np.float64]
    crossings: Crossings
    switching_extrema: NDArray[np.float64]
    special: SpecialPoint | None = None
    branch: int = 0
    newton_iterations: int = 0
    tangent_direction: float = 0.0  # d mu / ds along the branch
    switching_strikes: tuple[Strike, ...] = ()

    @property
    def symmetric(self) -> bool:
        return self.half_multipliers is not None

    def as_dict(self) -> dict[str, Any]:
        def pairs(values: NDArray[np.complex128]) -> list[list[float]]:
            return [[float(m.real), float(m.imag)] for m in values]

        return {
            "value": self.value,
            "state": self.state.tolist(),
            "period": self.period,
            "symmetric": self.symmetric,
            "multipliers": pairs(self.multipliers),
            "half_multipliers": None if self.half_multipliers is None
            else pairs(self.half_multipliers),
            "trivial_multiplier_error": self.trivial_multiplier_error,
            "stable": self.stable,
            "peaks": self.amplitudes.tolist(),  # (the format's name)
            "orbit": self.orbit.tolist(),
            "crossings": {"t": self.crossings.t.tolist(), "y": self.crossings.y.tolist(),
                          "section": self.crossings.section.tolist()},
            "switching_extrema": self.switching_extrema.tolist(),
            "switching_strikes": [strike.as_dict() for strike in self.switching_strikes],
            "special": None if self.special is None else self.special.as_dict(),
            "branch": self.branch,
            "newton_iterations": self.newton_iterations,
        }  # fmt: skip


@dataclass
class _Node:
    """A corrected point of a branch with what the next steps need."""

    corrected: Corrected
    point: OrbitPoint
    tangent: Vector  # unit, scaled unknowns

    @property
    def z(self) -> Vector:
        return self.corrected.z


@dataclass
class _Context:
    """What every point of one branch is built with."""

    shooting: Shooting
    settings: OrbitSettings
    section: Section | None
    branch: int


def _sorted(values: NDArray[Any]) -> NDArray[np.complex128]:
    return np.asarray(values[np.argsort(-np.abs(values), kind="stable")], dtype=np.complex128)


def _orbit_samples(context: _Context, x0: Vector, T: float, mu: float) -> Trajectory:
    shooting = context.shooting
    return shooting.trajectory(shooting.system, x0, T, mu, section=context.section,
                               sample_rate=context.settings.samples_per_orbit / T)  # fmt: skip


# A local extremum within this fraction of its switching function's spread over the orbit
# from zero is refined between the samples (its sign decides whether the orbit touches there).
_NEAR_SURFACE = 0.05


def _same(u: float, v: float) -> bool:
    """Whether two strikes' values are equal but for rounding: mirror images of each other."""
    return math.isclose(u, v, rel_tol=1e-6)


def switching_strikes(shooting: Shooting, samples: NDArray[np.float64], T: float,
                      mu: float) -> tuple[tuple[Strike, ...], NDArray[np.float64]]:  # fmt: skip
    """Every local extremum of each switching function over the orbit sampled by ``samples``
    (m + 1, n: equal steps over the period ``T``, the last closing it), as :class:`Strike` s,
    and ``switching_extrema`` (n_switches, 2): the largest and smallest value of each. Those
    near zero are refined between the samples on the flow."""
    system = shooting.system
    if not system.n_switches or system.switches is None:
        return (), np.zeros((0, 2))
    p = shooting.vector(mu)
    cyclic = samples[:-1]
    m = len(cyclic)
    values = system.evaluate_switches_along(cyclic, p)
    dt = T / m
    strikes: list[Strike] = []
    extrema = np.stack([values.max(axis=0), values.min(axis=0)], axis=1)
    for j in range(system.n_switches):
        column = values[:, j]
        spread = float(column.max() - column.min())
        if spread == 0.0:
            continue
        component = system.switch_sides[j] if j < len(system.switch_sides) else None
        for side, (name, sign) in enumerate((("max", 1.0), ("min", -1.0))):
            signed = sign * column
            peaks = np.flatnonzero((signed >= np.roll(signed, 1)) & (signed > np.roll(signed, -1)))
            found = []
            for k in peaks:
                time, value = float(k * dt), float(column[k])
                if abs(value) <= _NEAR_SURFACE * spread:
                    time, value = _refined(shooting, cyclic[k - 1], (k - 1) * dt, dt, mu, j, sign)
                    value = sign * max(sign * float(column[k]), sign * value)
                found.append((float(time / T % 1.0), value, k))
            best = max(sign * value for _, value, _ in found)
            deepest = min((i for i in range(len(found)) if _same(sign * found[i][1], best)),
                          key=lambda i: found[i][0])  # fmt: skip
            after = {i: (found[i][0] - found[deepest][0]) % 1.0 for i in range(len(found))}
            ordinals: dict[int, int] = {}
            for i in sorted(after, key=after.__getitem__):
                # On a symmetric orbit a strike half a period after another is its mirror image.
                mirror = [o for o in ordinals if shooting.symmetric
                          and abs(after[i] - after[o] - 0.5) <= 1.0 / m]  # fmt: skip
                ordinals[i] = ordinals[mirror[0]] if mirror else len(set(ordinals.values())) + 1
            for i, ordinal in ordinals.items():
                phase, value, k = found[i]
                there = 0 if component is None else int(np.sign(cyclic[k][component]))
                strikes.append(Strike(j, name, phase, value, ordinal, there))
            extrema[j, side] = sign * max(sign * value for _, value, _ in found)
    strikes.sort(key=lambda s: (s.switching_function, s.extremum != "max", s.phase))
    return tuple(strikes), extrema


def _refined(shooting: Shooting, start: Vector, t_start: float, dt: float, mu: float, j: int,
             sign: float) -> tuple[float, float]:  # fmt: skip
    """The time and value of the extremum of switching function ``j`` (a max for ``sign`` 1,
    a min for -1) within two sample steps ``dt`` after the state ``start`` at ``t_start``."""
    from scipy.optimize import minimize_scalar  # (here: its import takes most of a second)

    p = shooting.vector(mu)

    def value(tau: float) -> float:
        end = start if tau <= 0 else shooting.flow(start, tau, mu)
        return -sign * float(shooting.system.evaluate_switches(end, p)[j])

    best = minimize_scalar(value, bounds=(0.0, 2 * dt), method="bounded",
                           options={"xatol": 1e-9 * dt})  # fmt: skip
    return t_start + float(best.x), -sign * float(best.fun)


def _build_point(context: _Context, corrected: Corrected, direction: float,
                 special: SpecialPoint | None = None) -> OrbitPoint:  # fmt: skip
    shooting = context.shooting
    n = shooting.n
    z = corrected.z
    x0, T, mu = z[:n], float(z[n]), float(z[n + 1])
    eigenvalues = _sorted(np.linalg.eigvals(corrected.linearisation.map_derivative))
    half = eigenvalues if shooting.symmetric else None
    multipliers = eigenvalues**2 if half is not None else eigenvalues
    trivial = float(np.min(np.abs(eigenvalues - 1.0)))
    others = nontrivial(eigenvalues)
    trajectory = _orbit_samples(context, x0, T, mu)
    strikes, extrema = switching_strikes(shooting, trajectory.y, T, mu)
    return OrbitPoint(
        value=mu,
        state=x0.copy(),
        period=T,
        multipliers=multipliers,
        half_multipliers=half,
        trivial_multiplier_error=trivial,
        stable=bool(np.all(np.abs(others) < 1.0)),
        amplitudes=trajectory.amplitudes,
        orbit=trajectory.y,
        crossings=trajectory.crossings,
        switching_extrema=extrema,
        switching_strikes=strikes,
        special=special,
        branch=context.branch,
        newton_iterations=corrected.iterations,
        tangent_direction=direction,
    )


def _node(context: _Context, corrected: Corrected, orientation: Vector | None) -> _Node:
    scale = context.shooting.scale
    tangent = null_tangent(corrected.linearisation.jacobian, scale, orientation)
    n = context.shooting.n
    return _Node(corrected, _build_point(context, corrected, float(tangent[n + 1])), tangent)


# Test functions of the special points (see the module docstring), on nodes.
def _fold_test(node: _Node) -> float:
    return float(node.tangent[-1])


def _product_test(values: NDArray[np.complex128], shift: float) -> float:
    return float(np.prod(nontrivial(values) + shift).real)


def _symmetry_breaking_test(node: _Node) -> float:
    half = node.point.half_multipliers
    return math.nan if half is None else _product_test(half, 1.0)


def _period_doubling_test(node: _Node) -> float:
    return _product_test(node.point.multipliers, 1.0)


def _branch_point_test(node: _Node) -> float:
    return _product_test(node.point.multipliers, -1.0)


def _complex_pairs(node: _Node) -> NDArray[np.complex128]:
    """The non-trivial complex multipliers, without the pairs within 0.1 of +1: near a fold
    the trivial and the critical multiplier form a Jordan block, which rounding splits into
    such a pair."""
    m = nontrivial(node.point.multipliers)
    return m[(np.abs(m.imag) > 1e-9 * np.abs(m)) & (np.abs(m - 1.0) > 0.1)]


def _complex_outside(node: _Node) -> int:
    return int(np.sum(np.abs(_complex_pairs(node)) > 1.0))


def _neimark_sacker_test(node: _Node) -> float:
    complex_ = _complex_pairs(node)
    if complex_.size == 0:
        return math.nan
    return float(np.abs(complex_)[np.argmin(np.abs(np.abs(complex_) - 1.0))] - 1.0)


def _grazing_test(j: int, side: int) -> Callable[[_Node], float]:
    def test(node: _Node) -> float:
        return float(node.point.switching_extrema[j, side])

    return test


def _phase_gap(a: float, b: float) -> float:
    """The distance of two phases on the circle [0, 1)."""
    d = abs(a - b) % 1.0
    return min(d, 1.0 - d)


def _of_kind(point: OrbitPoint, j: int, extremum: str) -> list[Strike]:
    return [s for s in point.switching_strikes
            if s.switching_function == j and s.extremum == extremum]  # fmt: skip


def _nearest(phase: float, among: list[Strike]) -> Strike:
    """The strike of ``among`` (not empty) nearest in phase to ``phase``."""
    return min(among, key=lambda s: _phase_gap(s.phase, phase))


def nearest_strike(point: OrbitPoint, switching_function: int, extremum: str,
                   phase: float) -> Strike | None:  # fmt: skip
    """The strike of that switching function and kind on the orbit nearest to ``phase``."""
    strikes = _of_kind(point, switching_function, extremum)
    return _nearest(phase, strikes) if strikes else None


def _matched(before: list[Strike], after: list[Strike]) -> list[tuple[Strike, Strike]]:
    """The strikes of one function and kind at consecutive points that are the same strike:
    each the other's nearest in phase. A strike with no partner was born or died between
    them (a local extremum born with a neighbour of the other kind)."""

    if not before or not after:
        return []
    pairs = [(s, _nearest(s.phase, after)) for s in before]
    return [(s, o) for s, o in pairs if _nearest(o.phase, before) is s]


@dataclass(frozen=True)
class _Track:
    """Follows one strike along trial points: the strike of its function and kind nearest in
    phase to ``phase``; its value is the test function of that grazing."""

    switching_function: int
    extremum: str
    phase: float

    def find(self, node: _Node) -> Strike | None:
        return nearest_strike(node.point, self.switching_function, self.extremum, self.phase)

    def __call__(self, node: _Node) -> float:
        strike = self.find(node)
        return math.nan if strike is None else strike.value


@dataclass(frozen=True)
class _Event:
    kind: str
    test: Callable[[_Node], float]
    description: str
    switching_function: int | None = None
    extremum: str | None = None
    alone: bool = True  # grazing: no other strike of its kind beyond the surface at either end


def _grazing_events(a: _Node, b: _Node, j: int) -> list[_Event]:
    """The grazings of switching function ``j`` between ``a`` and ``b``: each strike (local
    extremum) matched between them whose value changes sign; a strike and its mirror image on
    a symmetric orbit (one ordinal) count once, the earlier in phase. Where the global
    extremum changes sign but no matched strike does (a strike born in the step), the global
    extremum is the test, as over the whole orbit."""
    found: list[_Event] = []
    for side, (name, sign) in enumerate((("max", 1.0), ("min", -1.0))):
        before, after = _of_kind(a.point, j, name), _of_kind(b.point, j, name)
        seen: set[int] = set()  # ordinals: a strike and its mirror image share one
        pairs = sorted(_matched(before, after), key=lambda pair: pair[0].phase)
        for s, o in pairs:
            if not s.value * o.value < 0 or s.ordinal in seen:
                continue
            seen.add(s.ordinal)
            # Apart from the surface elsewhere (but for its mirror image, grazing with it)?
            others = [*(x for x in before if x.ordinal != s.ordinal),
                      *(x for x in after if x.ordinal != o.ordinal)]  # fmt: skip
            alone = all(sign * x.value < 0 for x in others)
            middle = (s.phase + 0.5 * ((o.phase - s.phase + 0.5) % 1.0 - 0.5)) % 1.0
            description = (f"strike {s.ordinal} (the {name} at phase {s.phase:.4f}) of "
                           f"switching function {j} over the orbit")  # fmt: skip
            found.append(_Event(GRAZING, _Track(j, name, middle), description, j, name, alone))
        test = _grazing_test(j, side)
        fa, fb = test(a), test(b)
        if not seen and fa * fb < 0:
            found.append(_Event(GRAZING, test, f"the {name} of switching function {j} over the "
                                "orbit", j, name))  # fmt: skip
    return found


def _events(context: _Context, a: _Node, b: _Node) -> list[_Event]:
    """The special points between consecutive nodes ``a`` and ``b``, by sign changes."""

    def changes(test: Callable[[_Node], float]) -> bool:
        fa, fb = test(a), test(b)
        return math.isfinite(fa) and math.isfinite(fb) and fa * fb < 0

    found = []
    folded = changes(_fold_test)
    if folded:
        found.append(_Event(FOLD, _fold_test, "parameter component of the tangent"))
    if context.shooting.symmetric:
        if changes(_symmetry_breaking_test):
            found.append(_Event(SYMMETRY_BREAKING, _symmetry_breaking_test,
                                "a multiplier of the half-period map through -1"))  # fmt: skip
    else:
        if changes(_period_doubling_test):
            found.append(_Event(PERIOD_DOUBLING, _period_doubling_test,
                                "a multiplier through -1"))  # fmt: skip
        if not folded and changes(_branch_point_test):
            found.append(_Event(BRANCH_POINT, _branch_point_test,
                                "a non-trivial multiplier through +1"))  # fmt: skip
    if _complex_outside(a) != _complex_outside(b) and changes(_neimark_sacker_test):
        found.append(_Event(NEIMARK_SACKER, _neimark_sacker_test,
                            "a complex pair of multipliers through the unit circle"))  # fmt: skip
    for j in range(a.point.switching_extrema.shape[0] if context.settings.locate_grazing else 0):
        found.extend(_grazing_events(a, b, j))
    return found


class _Located(NamedTuple):
    node: _Node
    width: float  # of the final bracket in the parameter
    refined: bool  # False: the bracket of the step, not narrowed


def _locate(context: _Context, a: _Node, b: _Node, event: _Event) -> _Located:
    """The zero of ``event.test`` between ``a`` and ``b``: Illinois iterations on the chord
    fraction ``s``, trial points corrected orthogonally to the chord, until the bracket is at
    most ``special_tol`` wide in the parameter."""
    shooting, settings = context.shooting, context.settings
    scale = shooting.scale
    n = shooting.n
    chord = (b.z - a.z) / scale
    length = float(np.linalg.norm(chord))
    unit = chord / length
    w = unit / scale
    low, f_low, node_low = 0.0, event.test(a), a
    high, f_high, node_high = 1.0, event.test(b), b
    true_values = {id(a): abs(f_low), id(b): abs(f_high)}  # Illinois scales f_low, f_high
    side = 0
    for _ in range(60):
        width = abs(node_high.z[n + 1] - node_low.z[n + 1])
        if width <= settings.special_tol or high - low < 1e-13:
            break
        s = (low * f_high - high * f_low) / (f_high - f_low)
        if not low < s < high:
            s = 0.5 * (low + high)
        node = None
        for _ in range(4):  # a failed trial moves halfway to the nearer end of the bracket
            near_low = s - low < high - s
            nearer = node_low if near_low else node_high
            node = _trial(context, a.z + s * (b.z - a.z), w, nearer)
            if node is not None:
                break
            s = 0.5 * (s + (low if near_low else high))
        if node is None:
            break
        f = event.test(node)
        if not math.isfinite(f):
            break
        true_values[id(node)] = abs(f)
        if f == 0.0:
            return _Located(node, 0.0, True)
        if (f > 0) == (f_high > 0):
            high, f_high, node_high = s, f, node
            if side == -1:
                f_low *= 0.5
            side = -1
        else:
            low, f_low, node_low = s, f, node
            if side == 1:
                f_high *= 0.5
            side = 1
    width = abs(node_high.z[n + 1] - node_low.z[n + 1])
    best = min(node_low, node_high, key=lambda node: true_values[id(node)])
    if best is a or best is b:  # no trial point converged: the bracket is the step itself
        return _Located(best, width, False)
    return _Located(best, width, width <= settings.special_tol)


def _trial(context: _Context, guess: Vector, w: Vector, nearer: _Node) -> _Node | None:
    """A trial point of a search corrected on the hyperplane ``w . z = w . guess``: by chord
    iterations from ``nearer``'s Jacobian, then by Newton's method; None if both fail."""
    shooting, settings = context.shooting, context.settings
    n = shooting.n
    for corrector, iterations in ((settings.corrector, settings.max_newton),
                                  ("newton", 2 * settings.max_newton)):  # fmt: skip
        try:
            corrected = shooting.correct(
                guess, (w, float(w @ guess)), nearer.z[:n], tol=settings.newton_tol,
                max_iterations=iterations, corrector=corrector,
                jacobian=nearer.corrected.linearisation.jacobian,
            )  # fmt: skip
            return _node(context, corrected, nearer.tangent)
        except (ConvergenceError, np.linalg.LinAlgError):
            continue
    return None


class _SpecialNode(NamedTuple):
    position: float  # fraction of the chord from a to b (orders several in one step)
    node: _Node  # whose point carries its SpecialPoint


def _special_point(context: _Context, a: _Node, b: _Node, event: _Event) -> _SpecialNode:
    """The located special point as a node whose point carries its :class:`SpecialPoint`, and
    its position on the chord."""
    where = context
    if event.kind == GRAZING and event.alone:
        # Across a stiff contact the orbit map is barely smooth: locate the grazing orbit on
        # the smooth system whose piece is held as on the side where the orbit does not touch
        # that surface (it is an orbit of both: it touches with zero penetration). Not where
        # another strike is beyond the surface: the orbit needs both pieces, and the search
        # runs on the piecewise system (continuous in the parameter, smooth on either side).
        assert event.switching_function is not None
        f_a = event.test(a)
        apart = f_a < 0 if event.extremum == "max" else f_a > 0  # a does not touch
        side = (f_a if apart else event.test(b)) > 0
        where = replace(context, shooting=context.shooting.with_frozen_piece(
            event.switching_function, bool(side)))  # fmt: skip
    node, width, refined = _locate(where, a, b, event)
    turn = None
    if event.kind == FOLD:
        turn = "maximum" if a.tangent[-1] > 0 else "minimum"
    how = "Illinois on the chord" if refined else "not refined (bracket of the step)"
    strike = _located_strike(node, event)
    names = context.shooting.system.switch_names
    special = SpecialPoint(
        kind=event.kind, precision=float(width), located_by=f"{event.description}: {how}",
        refined=bool(refined), stable_before=a.point.stable, stable_after=b.point.stable,
        turn=turn,
        switching_function=event.switching_function, extremum=event.extremum,
        switching_name=None if strike is None or strike.switching_function >= len(names)
        else names[strike.switching_function],
        strike=None if strike is None else strike.ordinal,
        phase=None if strike is None else strike.phase,
        side=None if strike is None else strike.side,
    )  # fmt: skip
    position = float(np.linalg.norm(node.z - a.z)) / max(float(np.linalg.norm(b.z - a.z)), 1e-300)
    located = _Node(node.corrected, replace(node.point, special=special), node.tangent)
    return _SpecialNode(position, located)


def _located_strike(node: _Node, event: _Event) -> Strike | None:
    """The strike that grazes at the located orbit ``node``: the one followed, or for the
    global extremum its deepest (ordinal 1)."""
    if event.kind != GRAZING:
        return None
    if isinstance(event.test, _Track):
        return event.test.find(node)
    assert event.switching_function is not None and event.extremum is not None
    deepest = [s for s in _of_kind(node.point, event.switching_function, event.extremum)
               if s.ordinal == 1]  # fmt: skip
    return deepest[0] if deepest else None


class CycleGuess(NamedTuple):
    """A first guess of a periodic orbit: a state on it and its period [s]."""

    state: NDArray[np.float64]
    period: float


def cycle_from_hopf(
    system: System, p: ArrayLike, equilibrium: ArrayLike, amplitude: float
) -> CycleGuess:
    """A first guess of the small cycle born at a Hopf point: ``x0 = x_eq + a Re(v)``, with
    ``v`` the critical eigenvector scaled to unit max norm, and ``T = 2 pi / omega``."""
    parameters = np.ascontiguousarray(p, dtype=np.float64)
    x = np.asarray(equilibrium, dtype=np.float64)
    eigenvalues, vectors = np.linalg.eig(system.evaluate_jacobian(x, parameters))
    upper = np.flatnonzero(eigenvalues.imag > 0)
    k = int(upper[np.argmax(eigenvalues.real[upper])])
    v = vectors[:, k]
    v = v / v[np.argmax(np.abs(v))]  # real, unit-size largest component: a clean phase
    return CycleGuess(x + amplitude * v.real, float(2 * math.pi / eigenvalues[k].imag))


def is_symmetric_orbit(shooting: Shooting, z: Vector, tol: float = 1e-6) -> bool:
    """Whether the orbit through ``z`` has the spatio-temporal symmetry ``R x(t + T/2) = x(t)``
    to ``tol`` relative to its size."""
    if shooting.R is None:
        return False
    n = shooting.n
    x0, T, mu = z[:n], float(z[n]), float(z[n + 1])
    mirrored = shooting.R @ shooting.flow(x0, 0.5 * T, mu)
    size = float(np.max(np.abs(x0 / shooting.scale[:n])))
    return float(np.max(np.abs((mirrored - x0) / shooting.scale[:n]))) <= tol * max(size, 1.0)


@dataclass
class Start:
    """Where a branch starts: its shooting problem, first corrected point and direction."""

    shooting: Shooting
    corrected: Corrected
    direction: Vector  # scaled unknowns: the first tangent is oriented along it


def start_from_guess(
    system: System,
    base_vector: ArrayLike,
    parameter_index: int,
    first: ArrayLike,
    period: float,
    mu: float,
    *,
    second: tuple[ArrayLike, float] | None = None,
    state_scale: ArrayLike | None = None,
    mu_scale: float = 1.0,
    settings: OrbitSettings | None = None,
) -> Start:
    """The first point of a branch, corrected from an orbit guess ``first`` (n,) with ``period``
    and ``mu``: at fixed ``mu`` when ``second`` is None; with ``second = (x, mu2)`` (a second
    guess, for example a larger Hopf cycle) at fixed size along the line between them, which
    also sets the direction of continuation. ``state_scale`` (scalar or (n,)) and ``mu_scale``
    make the unknowns commensurate (default: the guess's size). With ``symmetry = "auto"`` an
    orbit found symmetric is then corrected on the half-period map."""
    settings = settings or OrbitSettings()
    base = np.ascontiguousarray(base_vector, dtype=np.float64)
    x_first = np.array(first, dtype=np.float64)
    n = x_first.size
    if state_scale is None:
        state_scale = max(float(np.max(np.abs(x_first))), 1e-12)
    states = np.broadcast_to(np.asarray(state_scale, dtype=np.float64), (n,))
    scale = np.concatenate([states, [period, mu_scale]])
    shooting = Shooting(system, base, parameter_index, False, scale, settings.rtol,
                        settings.atol, settings.method)  # fmt: skip
    z0 = np.concatenate([x_first, [period, mu]])
    if second is None:
        w = np.zeros(n + 2)
        w[n + 1] = 1.0
        constraint = (w, mu)
        direction = w.copy()
    else:
        x_second, mu_second = second
        z1 = np.concatenate([np.asarray(x_second, dtype=np.float64), [period, mu_second]])
        direction = (z1 - z0) / scale
        direction /= np.linalg.norm(direction)
        w = direction / scale  # fix the projection on the guess direction (a size), free mu
        constraint = (w, float(w @ z0))

    def correct(problem: Shooting, guess: Vector) -> Corrected:
        return problem.correct(guess, constraint, x_first, tol=settings.newton_tol,
                               max_iterations=settings.max_newton, corrector="newton")  # fmt: skip

    corrected = correct(shooting, z0)
    if settings.symmetry == "auto" and is_symmetric_orbit(shooting, corrected.z):
        shooting = shooting.with_formulation(True)
        corrected = correct(shooting, corrected.z)
    return Start(shooting, corrected, direction)


def continue_orbits(
    system: System,
    base_vector: ArrayLike,
    parameter_index: int,
    first: ArrayLike,
    period: float,
    mu: float,
    *,
    second: tuple[ArrayLike, float] | None = None,
    state_scale: ArrayLike | None = None,
    mu_scale: float = 1.0,
    settings: OrbitSettings | None = None,
    stop: Callable[[], bool] | None = None,
    section: Section | None = None,
) -> Iterator[OrbitPoint]:
    """Continue a branch of periodic orbits from a guess (see :func:`start_from_guess`), one
    point per step, located special points included as points of their own. A continuation that
    cannot go on raises :class:`ConvergenceError` after the points it produced."""
    settings = settings or OrbitSettings()
    start = start_from_guess(system, base_vector, parameter_index, first, period, mu,
                             second=second, state_scale=state_scale, mu_scale=mu_scale,
                             settings=settings)  # fmt: skip
    yield from follow_branch(start, settings, stop=stop, section=section)


def follow_branch(
    start: Start,
    settings: OrbitSettings,
    *,
    stop: Callable[[], bool] | None = None,
    section: Section | None = None,
    branch: int = 0,
    max_points: int | None = None,
) -> Iterator[OrbitPoint]:
    """The branch from ``start``: its first point, then one per step, special points located
    between them; until it leaves ``[mu_min, mu_max]`` or ``max_points`` (default
    ``settings.max_points``) are produced. Raises :class:`ConvergenceError` where it cannot go
    on."""
    shooting = start.shooting
    context = _Context(shooting, settings, section, branch)
    scale = shooting.scale
    n = shooting.n
    limit = settings.max_points if max_points is None else max_points
    current = _node(context, start.corrected, start.direction)
    yield current.point
    produced = 1
    ds = settings.ds
    z_previous = current.z - ds * current.tangent * scale
    visited: list[Vector] = []
    grow, keep = (3, 5) if settings.corrector == "newton" else (6, 9)
    while produced < limit:
        if stop is not None and stop():
            return
        predictor = current.z + ds * current.tangent * scale
        w = current.tangent / scale
        try:
            corrected = shooting.correct(
                predictor, (w, float(w @ predictor)), current.z[:n], tol=settings.newton_tol,
                max_iterations=settings.max_newton, corrector=settings.corrector,
                jacobian=current.corrected.linearisation.jacobian,
            )  # fmt: skip
            candidate = _node(context, corrected, current.tangent)
        except (ConvergenceError, np.linalg.LinAlgError):
            ds /= 2
            if ds >= settings.ds_min:
                continue
            # A corner of the branch (a grazing contact makes the orbit map non-smooth) stops
            # the tangent predictor: try to step over it along the secant of the last points.
            jumped = _jump(context, current, z_previous, settings.ds)
            if jumped is None:
                raise ConvergenceError(
                    f"continuation stopped at mu = {current.z[n + 1]:.9g}: no convergence with "
                    f"ds >= ds_min = {settings.ds_min}, nor past it along the secant"
                    f"{_near_singular(current)}"
                ) from None
            candidate = jumped
            ds = settings.ds
        located = sorted(
            (_special_point(context, current, candidate, event)
             for event in _events(context, current, candidate)),
            key=lambda item: item.position,
        )  # fmt: skip
        for _, special in located:
            yield special.point
            produced += 1
        # A sharp (non-smooth) turn makes the oriented tangent run back along the branch:
        # crawling forward moves away from the points k steps back (about k step lengths);
        # running back lands within a step length of one of them.
        visited.append(current.z / scale)
        step_length = float(np.linalg.norm((candidate.z - current.z) / scale))
        if (
            len(visited) > 4
            and float(np.min(np.linalg.norm(np.array(visited[:-4]) - candidate.z / scale, axis=1)))
            < 0.5 * step_length
        ):
            raise ConvergenceError(
                f"the branch runs back onto itself after mu = {current.z[n + 1]:.9g}: a "
                "non-smooth turning point (the smooth continuation ends there)"
            )
        yield candidate.point
        produced += 1
        z_previous = current.z
        iterations = candidate.corrected.iterations
        current = candidate
        if not settings.mu_min <= current.z[n + 1] <= settings.mu_max:
            return
        factor = 1.4 if iterations <= grow else 1.0 if iterations <= keep else 0.6
        ds = min(settings.ds_max, ds * factor)


def _near_singular(node: _Node) -> str:
    """A note when a second multiplier is close to 1: the corrector's Jacobian is then nearly
    singular (a fold, or a branch point such as a symmetry-breaking pitchfork of cycles)."""
    values = node.point.half_multipliers
    values = node.point.multipliers if values is None else values
    others = nontrivial(values)
    gap = float(np.min(np.abs(others - 1.0))) if others.size else math.inf
    if gap < 0.05:
        return (
            f"; a second Floquet multiplier lies within {gap:.3g} of 1: a branch point "
            "or fold of cycles is near"
        )
    return ""


def _jump(context: _Context, current: _Node, z_previous: Vector, ds: float) -> _Node | None:
    """Past a corner of the branch: correct a predictor 1, 2 or 4 steps ``ds`` along the
    secant ``z_previous -> z``; failing that, solve at fixed parameter values a little beyond
    the current one (natural continuation, in the direction of the last parameter change)."""
    shooting, settings = context.shooting, context.settings
    n = shooting.n
    scale = shooting.scale
    z = current.z
    secant = (z - z_previous) / scale
    norm = float(np.linalg.norm(secant))
    if norm == 0:
        return None
    secant = secant / norm

    def attempt(guess: Vector, constraint: tuple[Vector, float]) -> Corrected | None:
        try:
            return shooting.correct(guess, constraint, z[:n], tol=settings.newton_tol,
                                    max_iterations=settings.max_newton,
                                    corrector="newton")  # fmt: skip
        except (ConvergenceError, np.linalg.LinAlgError):
            return None

    for factor in (1.0, 2.0, 4.0):
        guess = z + factor * ds * secant * scale
        corrected = attempt(guess, (secant / scale, float(secant / scale @ guess)))
        if corrected is not None:
            return _node(context, corrected, secant)
    fix_mu = np.zeros(n + 2)
    fix_mu[n + 1] = 1.0
    sign = 1.0 if z[n + 1] >= z_previous[n + 1] else -1.0
    for offset in (0.1, 0.3, 1.0):
        target = float(z[n + 1] + sign * offset * ds * scale[n + 1])
        guess = z.copy()
        guess[n + 1] = target
        corrected = attempt(guess, (fix_mu, target))
        if corrected is None:
            continue
        moved = (corrected.z - z) / scale
        if float(np.linalg.norm(moved)) > 0:
            return _node(context, corrected, moved)
    return None
