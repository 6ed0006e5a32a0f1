"""Periodic orbits of any system and their continuation in a parameter: single shooting with a
Poincaré phase condition, Newton corrections on the monodromy matrix from the variational
equations, pseudo-arclength continuation with step control, Floquet multipliers, and the
detection of folds of cycles (refined), period doubling and Neimark-Sacker points.

Unknowns ``z = (x0, T, mu)``: a point of the orbit, its period, the parameter. Equations:
``phi_T(x0; mu) - x0 = 0`` (n), the phase condition ``(x0 - x_ref) . f(x_ref) = 0`` and the
arclength condition ``t_prev . (z - z_prev) = ds`` in scaled unknowns (``x / x_scale``,
``T / T_scale``, ``mu / mu_scale``). The Jacobian is ``[M - I, f(phi_T), d phi / d mu]`` with
the monodromy matrix ``M`` (the variational equations integrated with the state) and
``d phi / d mu`` by central differences (the system interface has no parameter derivative).
Where the vector field has kinks the located switching points keep ``M`` exact: the saltation
matrix of a continuous field is the identity (see :mod:`bogie.dynamics.system`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.integration import integrate
from bogie.dynamics.system import System
from bogie.errors import ConvergenceError, InputError

FOLD = "fold of cycles"
PERIOD_DOUBLING = "period doubling"
NEIMARK_SACKER = "Neimark-Sacker"
BRANCH_POINT = "branch point"  # a non-trivial multiplier through +1 (e.g. symmetry breaking)


@dataclass(frozen=True)
class OrbitSettings:
    """Validated settings of the corrector and the continuation."""

    rtol: float = 1e-10
    atol: float = 1e-13
    method: str = "DOP853"
    newton_tol: float = 1e-9  # on the scaled residual
    max_newton: int = 8
    ds: float = 0.05  # first arclength step, scaled unknowns
    ds_min: float = 1e-5
    ds_max: float = 0.5
    max_points: int = 200
    mu_min: float = -math.inf
    mu_max: float = math.inf
    fold_tol: float = 1e-5  # parameter accuracy of a refined fold
    samples_per_orbit: int = 200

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
        for name in ("rtol", "atol", "newton_tol", "fold_tol"):
            if not getattr(self, name) > 0:
                raise InputError(f"{name} must be > 0")


@dataclass(frozen=True)
class OrbitPoint:
    """A periodic orbit on the branch."""

    value: float  # the parameter
    state: NDArray[np.float64]  # x0, a point of the orbit
    period: float
    multipliers: NDArray[np.complex128]  # Floquet multipliers, by decreasing modulus
    trivial_multiplier_error: float  # distance of the closest multiplier to 1
    stable: bool
    peaks: NDArray[np.float64]  # max |x_i| over the orbit
    orbit: NDArray[np.float64]  # (m, n) samples over one period
    label: str | None = None  # special point: fold, period doubling, Neimark-Sacker
    newton_iterations: int = 0
    tangent_direction: float = 0.0  # d mu / ds along the branch

    def as_dict(self) -> dict[str, Any]:
        return {
            "value": self.value,
            "state": self.state.tolist(),
            "period": self.period,
            "multipliers": [[float(m.real), float(m.imag)] for m in self.multipliers],
            "trivial_multiplier_error": self.trivial_multiplier_error,
            "stable": self.stable,
            "peaks": self.peaks.tolist(),
            "orbit": self.orbit.tolist(),
            "label": self.label,
            "newton_iterations": self.newton_iterations,
        }


@dataclass
class _Problem:
    system: System
    base: NDArray[np.float64]
    index: int
    settings: OrbitSettings
    scale: NDArray[np.float64] = field(default_factory=lambda: np.ones(1))  # of z

    def vector(self, mu: float) -> NDArray[np.float64]:
        p = self.base.copy()
        p[self.index] = mu
        return p

    def options(self) -> dict[str, Any]:
        s = self.settings
        return {"method": s.method, "rtol": s.rtol, "atol": s.atol}

    def flow(self, x0: NDArray[np.float64], T: float, mu: float) -> NDArray[np.float64]:
        result = integrate(self.system, self.vector(mu), x0, T, **self.options())
        if not result.success:
            raise ConvergenceError(f"orbit integration failed: {result.message}")
        return result.y_final

    def flow_with_monodromy(
        self, x0: NDArray[np.float64], T: float, mu: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n = x0.size
        tangent = self.system.tangent_system(n)
        start = np.concatenate([x0, np.eye(n).ravel()])
        result = integrate(tangent, self.vector(mu), start, T, **self.options())
        if not result.success:
            raise ConvergenceError(f"variational integration failed: {result.message}")
        # Row j of the tangent block is the image of e_j: column j of M.
        return result.y_final[:n], result.y_final[n:].reshape(n, n).T

    def parameter_derivative(self, x0: NDArray[np.float64], T: float, mu: float) -> NDArray[Any]:
        delta = 1e-6 * max(1.0, abs(mu))
        return (self.flow(x0, T, mu + delta) - self.flow(x0, T, mu - delta)) / (2 * delta)


def _jacobian_rows(
    problem: _Problem, z: NDArray[np.float64], reference: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Residual (n + 1) and Jacobian (n + 1, n + 2) of periodicity and phase, and M."""
    n = z.size - 2
    x0, T, mu = z[:n], float(z[n]), float(z[n + 1])
    xT, M = problem.flow_with_monodromy(x0, T, mu)
    p = problem.vector(mu)
    f_ref = problem.system.evaluate(reference, p)
    residual = np.concatenate([xT - x0, [float((x0 - reference) @ f_ref)]])
    J = np.zeros((n + 1, n + 2))
    J[:n, :n] = M - np.eye(n)
    J[:n, n] = problem.system.evaluate(xT, p)
    J[:n, n + 1] = problem.parameter_derivative(x0, T, mu)
    J[n, :n] = f_ref
    return residual, J, M


def _null_tangent(
    J: NDArray[np.float64], scale: NDArray[np.float64], previous: NDArray[np.float64] | None
) -> NDArray[np.float64]:
    """Unit tangent (scaled unknowns) of the branch: the null vector of ``J`` (n + 1, n + 2),
    oriented along ``previous``."""
    _, _, vt = np.linalg.svd(J * scale[None, :])
    tangent = vt[-1]
    if previous is not None and tangent @ previous < 0:
        tangent = -tangent
    return np.asarray(tangent / np.linalg.norm(tangent), dtype=np.float64)


def _correct(
    problem: _Problem,
    predictor: NDArray[np.float64],
    tangent: NDArray[np.float64] | None,
    reference: NDArray[np.float64],
    anchor: NDArray[np.float64] | None = None,
    fixed: tuple[NDArray[np.float64], float] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int]:
    """Newton on periodicity + phase + one more equation: the pseudo-arclength condition
    ``tangent . (z - predictor) = 0`` (scaled), or ``fixed = (w, c)``: ``w . z = c``.
    Returns (z, Jacobian rows, monodromy, iterations)."""
    n = predictor.size - 2
    scale = problem.scale
    z = predictor.copy()
    settings = problem.settings
    for iteration in range(1, settings.max_newton + 1):
        residual, J, M = _jacobian_rows(problem, z, reference)
        if fixed is not None:
            w, c = fixed
            extra_row, extra_value = w, float(w @ z - c)
        else:
            assert tangent is not None
            extra_row = tangent / scale
            extra_value = float(tangent @ ((z - predictor) / scale))
        A = np.vstack([J, extra_row])
        b = np.concatenate([residual, [extra_value]])
        step = np.linalg.solve(A, -b)
        z = z + step
        size = float(np.max(np.abs(step / scale)))
        if not np.all(np.isfinite(z)) or z[n] <= 0:
            raise ConvergenceError("Newton diverged (non-finite or non-positive period)")
        if size <= settings.newton_tol:
            residual, J, M = _jacobian_rows(problem, z, reference)
            return z, J, M, iteration
    raise ConvergenceError(f"Newton did not converge in {settings.max_newton} iterations")


def _nontrivial(multipliers: NDArray[Any]) -> NDArray[Any]:
    """The Floquet multipliers without the trivial one (the one nearest 1: the flow direction)."""
    return np.delete(multipliers, int(np.argmin(np.abs(multipliers - 1.0))))


def _point(
    problem: _Problem,
    z: NDArray[np.float64],
    M: NDArray[np.float64],
    iterations: int,
    direction: float,
    label: str | None = None,
) -> OrbitPoint:
    n = z.size - 2
    x0, T, mu = z[:n], float(z[n]), float(z[n + 1])
    multipliers = np.linalg.eigvals(M)
    multipliers = multipliers[np.argsort(-np.abs(multipliers))]
    trivial = int(np.argmin(np.abs(multipliers - 1.0)))
    others = _nontrivial(multipliers)
    samples = problem.settings.samples_per_orbit
    trajectory = integrate(problem.system, problem.vector(mu), x0, T,
                           sample_rate=samples / T, **problem.options())  # fmt: skip
    return OrbitPoint(
        value=mu,
        state=x0.copy(),
        period=T,
        multipliers=np.asarray(multipliers, dtype=np.complex128),
        trivial_multiplier_error=float(abs(multipliers[trivial] - 1.0)),
        stable=bool(np.all(np.abs(others) < 1.0)),
        peaks=trajectory.peaks,
        orbit=trajectory.y,
        label=label,
        newton_iterations=iterations,
        tangent_direction=direction,
    )


def _branch_test(point: OrbitPoint) -> float:
    """prod (m_i - 1) over the non-trivial multipliers: real (conjugate pairs give
    |m - 1|^2 > 0), it changes sign exactly where a real multiplier passes through +1."""
    others = _nontrivial(point.multipliers)
    return float(np.prod(others - 1.0).real)


def _locate_branch_point(
    problem: _Problem, near: OrbitPoint, other: OrbitPoint, tol: float
) -> OrbitPoint | None:
    """The zero of :func:`_branch_test` between two points of the branch, by the secant method
    on the arclength fraction s of the chord from ``other`` (s = 0) to ``near`` (s = 1); each
    trial point is corrected on the hyperplane orthogonal to the chord.

    Close to a branch point the corrector's matrix is singular and Newton may fail there; then
    the zero is interpolated linearly in the parameter between the closest trial points on
    either side, and the nearer of them is returned with that value in its label."""
    n = near.state.size
    scale = problem.scale
    z_a = np.concatenate([other.state, [other.period, other.value]])
    z_b = np.concatenate([near.state, [near.period, near.value]])
    chord = (z_b - z_a) / scale
    length = float(np.linalg.norm(chord))
    if length == 0:
        return None
    chord /= length
    a, fa, b, fb = 0.0, _branch_test(other), 1.0, _branch_test(near)
    # Closest evaluated points on the negative and positive side: (test value, point).
    sides: dict[bool, tuple[float, OrbitPoint]] = {fa > 0: (fa, other), fb > 0: (fb, near)}
    mu_previous = near.value
    for _ in range(40):
        if fa == fb or not (math.isfinite(fa) and math.isfinite(fb)):
            return None
        target = b - fb * (b - a) / (fb - fa)
        corrected = None
        for retreat in (0.0, 0.3, 0.6, 0.9):  # back towards the last trial where it fails
            c = target + retreat * (b - target)
            try:
                corrected = _correct(problem, z_a + c * (z_b - z_a), chord, z_b[:n])
                break
            except (ConvergenceError, np.linalg.LinAlgError):
                continue
        if corrected is None:
            return _interpolated_branch_point(sides)
        z, _, M, iterations = corrected
        point = _point(problem, z, M, iterations, 0.0)
        value = _branch_test(point)
        if abs(value) < abs(sides.get(value > 0, (math.inf, point))[0]):
            sides[value > 0] = (value, point)
        if abs(point.value - mu_previous) <= tol and c == target:
            return _point(problem, z, M, iterations, 0.0, BRANCH_POINT)
        mu_previous = point.value
        a, fa, b, fb = b, fb, c, value
    return _interpolated_branch_point(sides)


def _interpolated_branch_point(sides: dict[bool, tuple[float, OrbitPoint]]) -> OrbitPoint | None:
    if True not in sides or False not in sides:
        return None
    (f_neg, p_neg), (f_pos, p_pos) = sides[False], sides[True]
    mu = p_neg.value + f_neg * (p_pos.value - p_neg.value) / (f_neg - f_pos)
    nearest = p_neg if abs(f_neg) < abs(f_pos) else p_pos
    spread = abs(p_pos.value - p_neg.value)
    return OrbitPoint(
        **{**vars(nearest), "label": f"{BRANCH_POINT} at {mu:.6f} (interpolated, +-{spread:.1e})"}
    )


def _near_branch_point(point: OrbitPoint) -> str:
    """A note when a second multiplier is close to 1: the corrector's Jacobian is then nearly
    singular (a fold, or a branch point such as a symmetry-breaking pitchfork of cycles)."""
    others = _nontrivial(point.multipliers)
    gap = float(np.min(np.abs(others - 1.0))) if others.size else math.inf
    if gap < 0.05:
        return (
            f"; a second Floquet multiplier lies within {gap:.3g} of 1: a branch point "
            "(symmetry-breaking pitchfork or fold of cycles) is near"
        )
    return ""


def _unstable_counts(point: OrbitPoint) -> tuple[int, int]:
    """Multipliers outside the unit circle (trivial one excluded): real negative, complex."""
    m = _nontrivial(point.multipliers)
    outside = m[np.abs(m) > 1.0]
    real = outside[np.abs(outside.imag) <= 1e-9 * np.abs(outside)]
    return int(np.sum(real.real < 0)), int(np.sum(np.abs(outside.imag) > 1e-9 * np.abs(outside)))


def cycle_from_hopf(
    system: System, p: ArrayLike, equilibrium: ArrayLike, amplitude: float
) -> tuple[NDArray[np.float64], float]:
    """A first guess of the small cycle born at a Hopf point: ``x0 = x_eq + a Re(v)``, with
    ``v`` the critical eigenvector scaled to unit max norm, and ``T = 2 pi / omega``."""
    parameters = np.ascontiguousarray(p, dtype=np.float64)
    x = np.asarray(equilibrium, dtype=np.float64)
    eigenvalues, vectors = np.linalg.eig(system.evaluate_jacobian(x, parameters))
    upper = np.flatnonzero(eigenvalues.imag > 0)
    k = int(upper[np.argmax(eigenvalues.real[upper])])
    v = vectors[:, k]
    v = v / v[np.argmax(np.abs(v))]  # real, unit-size largest component: a clean phase
    return x + amplitude * v.real, float(2 * math.pi / eigenvalues[k].imag)


def continue_orbits(
    system: System,
    base_vector: ArrayLike,
    parameter_index: int,
    first: ArrayLike,
    period: float,
    mu: float,
    *,
    second: tuple[ArrayLike, float] | None = None,
    state_scale: float | None = None,
    mu_scale: float = 1.0,
    settings: OrbitSettings | None = None,
    stop: Callable[[], bool] | None = None,
) -> Iterator[OrbitPoint]:
    """Continue a branch of periodic orbits, one point per step.

    ``first`` (n,) with ``period`` and ``mu`` is a guess of an orbit (from a simulation, or from
    :func:`cycle_from_hopf`); it is corrected at fixed ``mu`` when ``second`` is None. With
    ``second = (x, mu2)`` (a second guess, for example a larger Hopf cycle) the first two
    points are corrected at fixed size along the line between them, which also sets the
    direction of continuation. ``state_scale`` and ``mu_scale`` make the unknowns
    commensurate (default: the first orbit's size). Folds of cycles are refined to
    ``settings.fold_tol``; period doublings and Neimark-Sacker points are labelled.
    """
    settings = settings or OrbitSettings()
    base = np.ascontiguousarray(base_vector, dtype=np.float64)
    problem = _Problem(system, base, parameter_index, settings)
    x_first = np.array(first, dtype=np.float64)
    n = x_first.size
    size = state_scale or max(float(np.max(np.abs(x_first))), 1e-12)
    problem.scale = np.concatenate([np.full(n, size), [period, mu_scale]])
    scale = problem.scale

    z0 = np.concatenate([x_first, [period, mu]])
    if second is None:
        fix_mu = np.zeros(n + 2)
        fix_mu[n + 1] = 1.0
        z, J, M, iterations = _correct(problem, z0, None, x_first, fixed=(fix_mu, mu))
        tangent = _null_tangent(J, scale, None)
    else:
        x_second, mu_second = second
        z1_guess = np.concatenate([np.asarray(x_second, dtype=np.float64), [period, mu_second]])
        direction = (z1_guess - z0) / scale
        direction /= np.linalg.norm(direction)
        # Fix the projection on the guess direction (a size), free mu.
        w = direction / scale
        z, J, M, iterations = _correct(problem, z0, None, x_first, fixed=(w, float(w @ z0)))
        tangent = _null_tangent(J, scale, direction)
    current = _point(problem, z, M, iterations, float(tangent[n + 1]))
    yield current

    ds = settings.ds
    produced = 1
    z_previous = z - ds * tangent * scale
    visited: list[NDArray[np.float64]] = []
    previous_point: OrbitPoint | None = None
    while produced < settings.max_points:
        if stop is not None and stop():
            return
        predictor = z + ds * tangent * scale
        try:
            z_new, J_new, M_new, iterations = _correct(problem, predictor, tangent, z[:n])
        except (ConvergenceError, np.linalg.LinAlgError):
            ds /= 2
            if ds >= settings.ds_min:
                continue
            # A corner of the branch (a grazing contact makes the orbit map non-smooth) stops
            # the tangent predictor: try to step over it along the secant of the last points.
            jumped = _jump(problem, z, z_previous, settings.ds)
            if jumped is None and previous_point is not None and _near_branch_point(current):
                branch_point = _locate_branch_point(problem, current, previous_point,
                                                    settings.fold_tol)  # fmt: skip
                if branch_point is not None:
                    yield branch_point  # the smooth continuation ends at the branch point
                    return
            if jumped is None:
                raise ConvergenceError(
                    f"continuation stopped at mu = {z[n + 1]:.9g}: no convergence with "
                    f"ds >= ds_min = {settings.ds_min}, nor past it along the secant"
                    f"{_near_branch_point(current)}"
                ) from None
            z_new, J_new, M_new, iterations, secant = jumped
            tangent = secant
            ds = settings.ds
        tangent_new = _null_tangent(J_new, scale, tangent)
        candidate = _point(problem, z_new, M_new, iterations, float(tangent_new[n + 1]))
        label = None
        folded = bool(tangent[n + 1] * tangent_new[n + 1] < 0)
        if folded:
            try:
                fold = _refine_fold(problem, z, tangent, ds, settings.fold_tol)
            except (ConvergenceError, np.linalg.LinAlgError):
                fold = None
            if fold is not None:
                yield fold
                produced += 1
            else:
                label = f"{FOLD} (not refined)"
        before, after = _unstable_counts(current), _unstable_counts(candidate)
        test_before, test_after = _branch_test(current), _branch_test(candidate)
        # A fold passes a multiplier through +1 too: a branch point is such a pass without one.
        if (
            not folded
            and label is None
            and test_before * test_after < 0
            and math.isfinite(test_before * test_after)
        ):
            branch_point = _locate_branch_point(problem, candidate, current, settings.fold_tol)
            if branch_point is not None:
                yield branch_point
                produced += 1
            else:
                label = f"{BRANCH_POINT} (not refined)"
        if label is not None:
            pass
        elif before[0] != after[0]:
            label = PERIOD_DOUBLING
        elif before[1] != after[1]:
            label = NEIMARK_SACKER
        if label is not None:
            candidate = _point(problem, z_new, M_new, iterations, float(tangent_new[n + 1]),
                               label)  # fmt: skip
        # A sharp (non-smooth) turn makes the oriented tangent run back along the branch.
        visited.append(z / scale)
        earlier = np.array(visited[:-4]) if len(visited) > 4 else None
        # Crawling forward moves away from the points k steps back (about k step lengths);
        # running back lands within a step length of one of them.
        step_length = float(np.linalg.norm((z_new - z) / scale))
        if (
            earlier is not None
            and float(np.min(np.linalg.norm(earlier - z_new / scale, axis=1))) < 0.5 * step_length
        ):
            raise ConvergenceError(
                f"the branch runs back onto itself after mu = {z[n + 1]:.9g}: a non-smooth "
                "turning point (the smooth continuation ends there)"
            )
        yield candidate
        produced += 1
        previous_point = current
        z_previous = z
        current, z, tangent = candidate, z_new, tangent_new
        if not settings.mu_min <= z[n + 1] <= settings.mu_max:
            return
        ds = min(
            settings.ds_max, ds * (1.4 if iterations <= 3 else 1.0 if iterations <= 5 else 0.6)
        )


def _jump(
    problem: _Problem, z: NDArray[np.float64], z_previous: NDArray[np.float64], ds: float
) -> (
    tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int, NDArray[np.float64]]
    | None
):
    """Past a corner of the branch: correct a predictor 1, 2 or 4 steps ``ds`` along the
    secant ``z_previous -> z``; failing that, solve at fixed parameter values a little beyond
    the current one (natural continuation, in the direction of the last parameter change
    first) from the current orbit. Returns the corrected point and a unit direction."""
    n = z.size - 2
    scale = problem.scale
    secant = (z - z_previous) / scale
    norm = float(np.linalg.norm(secant))
    if norm == 0:
        return None
    secant = secant / norm
    for factor in (1.0, 2.0, 4.0):
        try:
            corrected = _correct(problem, z + factor * ds * secant * scale, secant, z[:n])
        except (ConvergenceError, np.linalg.LinAlgError):
            continue
        return (*corrected, secant)
    fix_mu = np.zeros(n + 2)
    fix_mu[n + 1] = 1.0
    forward = 1.0 if z[n + 1] >= z_previous[n + 1] else -1.0
    for sign in (forward,):
        for offset in (0.1, 0.3, 1.0):
            target = float(z[n + 1] + sign * offset * ds * scale[n + 1])
            guess = z.copy()
            guess[n + 1] = target
            try:
                corrected = _correct(problem, guess, None, z[:n], fixed=(fix_mu, target))
            except (ConvergenceError, np.linalg.LinAlgError):
                continue
            moved = (corrected[0] - z) / scale
            if float(np.linalg.norm(moved)) == 0:
                continue
            return (*corrected, moved / np.linalg.norm(moved))
    return None


def _refine_fold(
    problem: _Problem, z: NDArray[np.float64], tangent: NDArray[np.float64], ds: float, tol: float
) -> OrbitPoint | None:
    """The fold between ``z`` and the next point (at arclength ``ds``): the zero of the
    parameter component of the tangent, by the secant method on the arclength."""
    n = z.size - 2
    scale = problem.scale

    def at(s: float) -> tuple[float, NDArray[np.float64], NDArray[np.float64], int]:
        zz, J, M, iterations = _correct(problem, z + s * tangent * scale, tangent, z[:n])
        t = _null_tangent(J, scale, tangent)
        return float(t[n + 1]), zz, M, iterations

    a, b = 0.0, ds
    fa = float(tangent[n + 1])
    fb, zb, Mb, ib = at(b)
    previous_mu = math.inf
    for _ in range(30):
        c = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not min(a, b) < c < max(a, b):
            c = 0.5 * (a + b)
        fc, zc, Mc, ic = at(c)
        if fc * fb < 0:
            a, fa = b, fb
        b, fb, zb, Mb, ib = c, fc, zc, Mc, ic
        if abs(zb[n + 1] - previous_mu) <= tol:
            return _point(problem, zb, Mb, ib, fb, FOLD)
        previous_mu = float(zb[n + 1])
    return None
