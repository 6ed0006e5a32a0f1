"""Periodic orbits of any system and their continuation in a parameter: shooting on the full or,
for symmetric cycles, the half-period map (:mod:`bogie.dynamics.shooting`), pseudo-arclength
continuation with step control, Floquet multipliers, and special points located between the
points of a branch and typed as data: folds, symmetry-breaking pitchforks, period doublings,
Neimark-Sacker points, branch points and grazing of the system's switching surfaces.

The points of a branch and the settings are in :mod:`bogie.dynamics.orbits`; the special
points' test functions, their detection and location in :mod:`bogie.dynamics.events`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.equilibria import critical_pair
from bogie.dynamics.events import events_between, special_point
from bogie.dynamics.integration import Section
from bogie.dynamics.orbits import Context, Node, OrbitPoint, OrbitSettings, make_node
from bogie.dynamics.shooting import Corrected, Shooting, Vector, nontrivial
from bogie.dynamics.system import System
from bogie.errors import ConvergenceError


class CycleGuess(NamedTuple):
    """A first guess of a periodic orbit: a state on it and its period [s]."""

    state: NDArray[np.float64]
    period: float


def cycle_from_hopf(
    system: System,
    p: ArrayLike,
    equilibrium: ArrayLike,
    amplitude: float,
    *,
    frequency: float | None = None,
) -> CycleGuess:
    """A first guess of the small cycle born at a Hopf point: ``x0 = x_eq + a Re(v)``, with
    ``v`` the critical eigenvector scaled to unit max norm, and ``T = 2 pi / omega``.
    ``frequency``: the Hopf pair's [rad/s] (default: the rightmost pair; see
    :func:`bogie.dynamics.equilibria.critical_pair`)."""
    parameters = np.ascontiguousarray(p, dtype=np.float64)
    x = np.asarray(equilibrium, dtype=np.float64)
    eigenvalues, vectors = np.linalg.eig(system.evaluate_jacobian(x, parameters))
    k = critical_pair(eigenvalues, frequency)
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
    symmetric: bool | None = None,
) -> Start:
    """The first point of a branch, corrected from an orbit guess ``first`` (n,) with ``period``
    and ``mu``: at fixed ``mu`` when ``second`` is None; with ``second = (x, mu2)`` (a second
    guess, for example a larger Hopf cycle) at fixed size along the line between them, which
    also sets the direction of continuation. ``state_scale`` (scalar or (n,)) and ``mu_scale``
    make the unknowns commensurate (default: the guess's size). With ``symmetry = "auto"`` an
    orbit found symmetric is then corrected on the half-period map; ``symmetric`` (True or
    False) chooses the formulation from the start instead (a guess of a symmetric orbit beside
    a symmetry-breaking point, where asymmetric orbits lie close by, stays symmetric)."""
    settings = settings or OrbitSettings()
    base = np.ascontiguousarray(base_vector, dtype=np.float64)
    x_first = np.array(first, dtype=np.float64)
    n = x_first.size
    if state_scale is None:
        state_scale = max(float(np.max(np.abs(x_first))), 1e-12)
    states = np.broadcast_to(np.asarray(state_scale, dtype=np.float64), (n,))
    scale = np.concatenate([states, [period, mu_scale]])
    shooting = Shooting(
        system,
        base,
        parameter_index,
        bool(symmetric),
        scale,
        settings.rtol,
        settings.atol,
        settings.method,
    )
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
        return problem.correct(
            guess,
            constraint,
            x_first,
            tol=settings.newton_tol,
            max_iterations=settings.max_newton,
            corrector="newton",
        )

    corrected = correct(shooting, z0)
    if (
        symmetric is None
        and settings.symmetry == "auto"
        and is_symmetric_orbit(shooting, corrected.z)
    ):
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
    start = start_from_guess(
        system,
        base_vector,
        parameter_index,
        first,
        period,
        mu,
        second=second,
        state_scale=state_scale,
        mu_scale=mu_scale,
        settings=settings,
    )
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
    context = Context(shooting, settings, section, branch)
    scale = shooting.scale
    n = shooting.n
    limit = settings.max_points if max_points is None else max_points
    current = make_node(context, start.corrected, start.direction)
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
                predictor,
                (w, float(w @ predictor)),
                current.z[:n],
                tol=settings.newton_tol,
                max_iterations=settings.max_newton,
                corrector=settings.corrector,
                jacobian=current.corrected.linearisation.jacobian,
            )
            candidate = make_node(context, corrected, current.tangent)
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
            (
                special_point(context, current, candidate, event)
                for event in events_between(context, current, candidate)
            ),
            key=lambda item: item.position,
        )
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


def _near_singular(node: Node) -> str:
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


def _jump(context: Context, current: Node, z_previous: Vector, ds: float) -> Node | None:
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
            return shooting.correct(
                guess,
                constraint,
                z[:n],
                tol=settings.newton_tol,
                max_iterations=settings.max_newton,
                corrector="newton",
            )
        except (ConvergenceError, np.linalg.LinAlgError):
            return None

    for factor in (1.0, 2.0, 4.0):
        guess = z + factor * ds * secant * scale
        corrected = attempt(guess, (secant / scale, float(secant / scale @ guess)))
        if corrected is not None:
            return make_node(context, corrected, secant)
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
            return make_node(context, corrected, moved)
    return None
