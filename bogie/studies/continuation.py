"""Continuation of the bogie's hunting cycles from the Hopf point of the stationary solution:
the branch of periodic orbits with Floquet multipliers, its folds (the fold of cycles C is the
nonlinear critical speed), period doublings and Neimark-Sacker points (views 1 and 3 of
docs/figures.md)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from bogie.dynamics.branching import SWITCHES, BranchEnd, BranchStart, follow_tree
from bogie.dynamics.equilibria import HopfPoint
from bogie.dynamics.orbits import OrbitPoint, OrbitSettings
from bogie.dynamics.periodic import Start, cycle_from_hopf, follow_branch, start_from_guess
from bogie.dynamics.system import System
from bogie.errors import ConvergenceError, InputError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE, BOGIE_COMPLEX_STEP, state
from bogie.studies.branches import is_critical_fold
from bogie.studies.options import Disturbance, Speed
from bogie.studies.simulate import SECTIONS, simulate
from bogie.studies.stationary import StationaryOptions, hopf_point

# The scale of the unknowns: 1 mm of a state component weighs like 1 m/s of speed.
STATE_SCALE = 1e-3


class ContinuationOptions(StationaryOptions):
    """The Hopf point, the root locus, and the tree of periodic branches: the symmetric cycles
    born at the Hopf point (on the half-period map; or, with from_speed, the branch through
    the attractor simulated there) with Floquet multipliers, their special points located
    (folds F and C, symmetry-breaking points D, period doublings PD, Neimark-Sacker points
    NS, flange grazings G), and the branches started at them."""

    max_points: int = Field(600, ge=2, description="most points of the periodic branches, in all")
    amplitude: float = Field(3e-4, gt=0, lt=5e-3, description="first cycle's size [m]")
    switch: Literal[tuple(SWITCHES)] = Field(  # type: ignore[valid-type]
        "all",
        description="start new branches at symmetry-breaking points D (the two mirror-image "
        "asymmetric branches), at period doublings PD (the doubled branch), at both, or none",
    )
    from_speed: Speed | None = Field(
        None,
        description="continue instead the periodic orbits through the attractor "
        "simulated at this speed from the disturbance (e.g. the asymmetric cycles beyond D) "
        "[m/s]",
    )
    disturbance: Disturbance = Field(
        {"yw1": 0.012},
        description="initial state for from_speed, the rest zero [m, rad, m/s, rad/s]",
    )
    toward: Literal["up", "down"] = Field(
        "up", description="first direction along the speed for from_speed"
    )


def branch_settings(
    v_min: float,
    v_max: float,
    max_points: int = 600,
    rtol: float = 1e-10,
    atol: float = 1e-13,
    *,
    baseline: bool = False,
) -> OrbitSettings:
    """The continuation settings of the bogie's branches within ``[v_min, v_max]`` [m/s].

    ``baseline``: the method before the half-period map (kept to measure against, see
    ``bench/bench_continuation.py``): full period always, a fresh Jacobian at every Newton
    iteration, at most 8 iterations, no grazing points. It also wants
    :data:`BASELINE_SYSTEM`."""
    # Newton's tolerance well above the integration error: near a branch point the corrector's
    # matrix is ill-conditioned and amplifies that error.
    method = (
        {"corrector": "newton", "symmetry": "off", "max_newton": 8, "locate_grazing": False}
        if baseline
        else {}
    )
    return OrbitSettings(
        rtol=rtol,
        atol=atol,
        newton_tol=1e-8,
        ds=0.2,
        ds_max=2.0,
        max_points=max_points,
        mu_min=v_min,
        mu_max=v_max,
        **method,  # type: ignore[arg-type]
    )


# The baseline's vector field: derivatives by complex step.
BASELINE_SYSTEM = BOGIE_COMPLEX_STEP


def periodic_branch_from_hopf(
    params: BogieParams,
    *,
    v_min: float = 40.0,
    v_max: float = 140.0,
    amplitude: float = 3e-4,
    hopf: HopfPoint | None = None,
    settings: OrbitSettings | None = None,
    stop: Callable[[], bool] | None = None,
    system: System = BOGIE,
) -> Iterator[OrbitPoint]:
    """The branch of periodic orbits born at the Hopf point, one point per continuation step,
    until it leaves ``[v_min, v_max]`` [m/s] or ``settings.max_points`` are produced.

    It starts from two small cycles of the linearisation (largest displacement ``amplitude``
    and 1.5 times that [m]); their corrections fix the direction. A continuation that cannot go
    on raises :class:`bogie.errors.ConvergenceError` after the points it produced.
    """
    settings = settings or branch_settings(v_min, v_max)
    start = start_from_hopf(
        params,
        v_min=v_min,
        v_max=v_max,
        amplitude=amplitude,
        hopf=hopf,
        settings=settings,
        system=system,
    )
    yield from follow_branch(start, settings, stop=stop, section=SECTIONS)


def start_from_hopf(
    params: BogieParams,
    *,
    v_min: float = 40.0,
    v_max: float = 140.0,
    amplitude: float = 3e-4,
    hopf: HopfPoint | None = None,
    settings: OrbitSettings | None = None,
    system: System = BOGIE,
) -> Start:
    """The first point of the branch of hunting cycles born at the Hopf point (see
    :func:`periodic_branch_from_hopf`), continued on the half-period map (the cycles born there
    are symmetric)."""
    if not 0 < amplitude < 5e-3:
        raise InputError(f"amplitude must be in (0, 5 mm); got {amplitude}")
    hopf = hopf or hopf_point(params, v_min, v_max)
    p = params.to_vector(hopf.value)
    direction, period = cycle_from_hopf(BOGIE, p, np.zeros(BOGIE.dimension), 1.0)
    unit = direction / np.abs(direction[:7]).max()  # largest displacement 1 m
    return start_from_guess(
        system,
        params.to_vector(1.0),
        0,
        amplitude * unit,
        period,
        hopf.value,
        second=(1.5 * amplitude * unit, hopf.value),
        state_scale=STATE_SCALE,
        mu_scale=1.0,
        settings=settings or branch_settings(v_min, v_max),
    )


def branch_tree_from_hopf(
    params: BogieParams,
    *,
    v_min: float = 40.0,
    v_max: float = 140.0,
    switch: str = "all",
    hopf: HopfPoint | None = None,
    settings: OrbitSettings | None = None,
    stop: Callable[[], bool] | None = None,
) -> Iterator[OrbitPoint | BranchStart | BranchEnd]:
    """The tree of periodic branches from the Hopf point: the symmetric hunting cycles (on the
    half-period map), the two mirror-image asymmetric branches born at each symmetry-breaking
    point D, the doubled branches born at each period doubling (``switch``: which of them to
    start, see :data:`bogie.dynamics.branching.SWITCHES`), ``settings.max_points`` in all.
    Points carry their branch id; :class:`BranchStart` / :class:`BranchEnd` records frame
    each branch."""
    settings = settings or branch_settings(v_min, v_max)
    start = start_from_hopf(params, v_min=v_min, v_max=v_max, hopf=hopf, settings=settings)
    yield from follow_tree(start, settings, switch=switch, section=SECTIONS, stop=stop)


def simulated_cycle(
    params: BogieParams,
    V: float,
    y0: ArrayLike | None = None,
    *,
    transient: float = 40.0,
    periods: int = 16,
    tol: float = 1e-4,
) -> tuple[NDArray[np.float64], float]:
    """A point of the periodic attractor reached at speed ``V`` [m/s] from ``y0`` (default
    ``yw1 = 12 mm``) after ``transient`` seconds, and its period [s]: the last Sigma1 crossing
    and the time back to the latest earlier crossing within ``tol`` of it (relative to the
    state's size), so that period-k orbits get their whole period. Raises InputError when the
    motion there is not periodic (within ``periods`` Sigma1 crossings)."""
    start = state(yw1=0.012) if y0 is None else np.asarray(y0, dtype=np.float64)
    first = simulate(
        params, V, start, transient, sample_rate=0, sections=False, rtol=1e-10, atol=1e-13
    )
    if not first.success:
        raise InputError(f"the transient at {V} m/s failed: {first.message}")
    # Long enough for `periods` cycles of the slowest hunting (about 1 Hz).
    run = simulate(params, V, first.y_final, float(periods), sample_rate=0, rtol=1e-10, atol=1e-13)
    crossings = run.crossings.on(1)
    if not run.success or len(crossings) < 2:
        raise InputError(f"no oscillation at {V} m/s from that state ({run.message})")
    last = crossings.y[-1]
    size = float(np.max(np.abs(last[:7])))
    for k in range(len(crossings) - 2, -1, -1):
        if np.max(np.abs(crossings.y[k] - last)) <= tol * size:
            return last.copy(), float(crossings.t[-1] - crossings.t[k])
    raise InputError(
        f"the motion at {V} m/s is not periodic within {len(crossings)} Sigma1 crossings "
        f"(tolerance {tol} of its size): nothing to continue"
    )


def periodic_branch_from_speed(
    params: BogieParams,
    V: float,
    y0: ArrayLike | None = None,
    *,
    toward: str = "up",
    transient: float = 40.0,
    v_min: float = 40.0,
    v_max: float = 140.0,
    settings: OrbitSettings | None = None,
    stop: Callable[[], bool] | None = None,
) -> Iterator[OrbitPoint]:
    """The branch of periodic orbits through the attractor that the bogie reaches at speed
    ``V`` [m/s] from ``y0`` (see :func:`simulated_cycle`), continued first ``toward`` higher
    ("up") or lower ("down") speeds: a way onto branches that do not start at the Hopf point,
    such as the asymmetric cycles beyond the branch point D."""
    settings = settings or branch_settings(v_min, v_max)
    start = start_from_speed(params, V, y0, toward=toward, transient=transient, settings=settings)
    yield from follow_branch(start, settings, stop=stop, section=SECTIONS)


def start_from_speed(
    params: BogieParams,
    V: float,
    y0: ArrayLike | None = None,
    *,
    toward: str = "up",
    transient: float = 40.0,
    settings: OrbitSettings,
) -> Start:
    """The first point of the branch through the attractor simulated at ``V`` (see
    :func:`periodic_branch_from_speed`)."""
    if toward not in ("up", "down"):
        raise InputError(f"toward must be 'up' or 'down'; got {toward!r}")
    x0, period = simulated_cycle(params, V, y0, transient=transient)
    # A second guess a little further on sets the direction: the two are corrected at their
    # speeds (the line between them is along the speed only).
    step = 0.1 if toward == "up" else -0.1
    return start_from_guess(
        BOGIE,
        params.to_vector(1.0),
        0,
        x0,
        period,
        float(V),
        second=(x0, float(V) + step),
        state_scale=STATE_SCALE,
        mu_scale=1.0,
        settings=settings,
    )


def fold_of_cycles(
    params: BogieParams,
    *,
    v_min: float = 40.0,
    v_max: float = 140.0,
    hopf: HopfPoint | None = None,
    settings: OrbitSettings | None = None,
) -> OrbitPoint:
    """The fold of cycles C (:func:`bogie.studies.branches.is_critical_fold`): the first turning
    point of the branch from the Hopf point at a minimum of the speed where the cycles change
    stability; above it hunting is possible (the nonlinear critical speed). The continuation
    stops there. Raises ConvergenceError if the branch leaves ``[v_min, v_max]`` or ends before
    such a fold."""
    for point in periodic_branch_from_hopf(
        params, v_min=v_min, v_max=v_max, hopf=hopf, settings=settings
    ):
        if is_critical_fold(point):
            return point
    raise ConvergenceError(
        f"the branch from the Hopf point has no fold of cycles at a minimum of the speed in "
        f"[{v_min}, {v_max}] m/s"
    )
