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
from bogie.dynamics.periodic import Start, follow_branch, start_from_guess
from bogie.dynamics.point_curves import start_from_hopf_point
from bogie.dynamics.system import System
from bogie.errors import ConvergenceError, InputError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE, BOGIE_COMPLEX_STEP
from bogie.studies.branches import is_critical_fold
from bogie.studies.options import Disturbance, Speed, form, initial_state
from bogie.studies.simulate import SECTIONS, simulate
from bogie.studies.stationary import StationaryOptions, hopf_point

# The switches in words, as the page's form offers them.
SWITCH_WORDS = {
    "all": "D and PD",
    "D": "D (asymmetric cycles)",
    "PD": "PD (doubled period)",
    "none": "none",
}
# The scale of the unknowns: 1 mm of a state component weighs like 1 m/s of speed.
STATE_SCALE = 1e-3


class ContinuationOptions(StationaryOptions):
    """The Hopf point, the root locus, and the tree of periodic branches: the symmetric cycles
    born at the Hopf point (on the half-period map; or, with from_speed, the branch through
    the attractor simulated there) with Floquet multipliers, their special points located
    (folds F and C, symmetry-breaking points D, period doublings PD, Neimark-Sacker points
    NS, flange grazings G), and the branches started at them."""

    max_points: int = Field(
        600,
        ge=2,
        description="most points of the periodic branches, in all",
        json_schema_extra=form("most points", 2),
    )
    amplitude: float = Field(3e-4, gt=0, lt=5e-3, description="first cycle's size [m]")
    switch: Literal[tuple(SWITCHES)] = Field(  # type: ignore[valid-type]
        "all",
        description="start new branches at symmetry-breaking points D (the two mirror-image "
        "asymmetric branches), at period doublings PD (the doubled branch), at both, or none",
        json_schema_extra=form("new branches at", 3, choices=SWITCH_WORDS),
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
    options: ContinuationOptions,
    rtol: float = 1e-10,
    atol: float = 1e-13,
    *,
    baseline: bool = False,
) -> OrbitSettings:
    """The continuation settings of the bogie's branches the options ask for: within
    ``[v_min, v_max]`` [m/s], at most ``max_points`` in all.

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
        max_points=options.max_points,
        mu_min=options.v_min,
        mu_max=options.v_max,
        **method,  # type: ignore[arg-type]
    )


# The baseline's vector field: derivatives by complex step.
BASELINE_SYSTEM = BOGIE_COMPLEX_STEP


def periodic_branch_from_hopf(
    params: BogieParams,
    options: ContinuationOptions,
    *,
    hopf: HopfPoint | None = None,
    settings: OrbitSettings | None = None,
    stop: Callable[[], bool] | None = None,
    system: System = BOGIE,
) -> Iterator[OrbitPoint]:
    """The branch of periodic orbits born at the Hopf point, one point per continuation step,
    until it leaves the options' ``[v_min, v_max]`` [m/s] or ``settings.max_points`` (by
    default the options' ``max_points``) are produced.

    It starts from two small cycles of the linearisation (largest displacement ``amplitude``
    and 1.5 times that [m]); their corrections fix the direction. A continuation that cannot go
    on raises :class:`bogie.errors.ConvergenceError` after the points it produced.
    """
    settings = settings or branch_settings(options)
    start = start_from_hopf(params, options, hopf=hopf, settings=settings, system=system)
    yield from follow_branch(start, settings, stop=stop, section=SECTIONS)


def start_from_hopf(
    params: BogieParams,
    options: ContinuationOptions,
    *,
    hopf: HopfPoint | None = None,
    settings: OrbitSettings | None = None,
    system: System = BOGIE,
) -> Start:
    """The first point of the branch of hunting cycles born at the Hopf point (``hopf``, or
    else the one in the options' speeds; see :func:`periodic_branch_from_hopf`), continued on
    the half-period map (the cycles born there are symmetric)."""
    hopf = hopf or hopf_point(params, options)
    return start_from_hopf_point(
        system,
        params.to_vector(1.0),
        0,
        hopf.value,
        np.zeros(BOGIE.dimension),
        options.amplitude,
        settings or branch_settings(options),
        state_scale=STATE_SCALE,
        measured=7,  # (largest displacement ``amplitude`` [m])
        frequency=hopf.frequency,
    )


def branch_start(
    params: BogieParams,
    options: ContinuationOptions,
    *,
    hopf: HopfPoint | None = None,
    settings: OrbitSettings | None = None,
) -> Start:
    """The first point of the continuation the options ask for: through the attractor
    simulated at ``from_speed`` (:func:`start_from_speed`), or else at the Hopf point
    (:func:`start_from_hopf`)."""
    if options.from_speed is not None:
        return start_from_speed(params, options, settings=settings)
    return start_from_hopf(params, options, hopf=hopf, settings=settings)


def branch_tree(
    params: BogieParams,
    options: ContinuationOptions,
    *,
    hopf: HopfPoint | None = None,
    stop: Callable[[], bool] | None = None,
) -> Iterator[OrbitPoint | BranchStart | BranchEnd]:
    """The tree of periodic branches the options ask for, from the Hopf point (or from
    ``from_speed``): the symmetric hunting cycles (on the half-period map), the two
    mirror-image asymmetric branches born at each symmetry-breaking point D, the doubled
    branches born at each period doubling (``switch``: which of them to start, see
    :data:`bogie.dynamics.branching.SWITCHES`), ``max_points`` in all. Points carry their
    branch id; :class:`BranchStart` / :class:`BranchEnd` records frame each branch."""
    settings = branch_settings(options)
    start = branch_start(params, options, hopf=hopf, settings=settings)
    yield from follow_tree(start, settings, switch=options.switch, section=SECTIONS, stop=stop)


def simulated_cycle(
    params: BogieParams,
    V: float,
    y0: ArrayLike,
    *,
    transient: float = 40.0,
    periods: int = 16,
    tol: float = 1e-4,
) -> tuple[NDArray[np.float64], float]:
    """A point of the periodic attractor reached at speed ``V`` [m/s] from ``y0`` (14,) after
    ``transient`` seconds, and its period [s]: the last Sigma1 crossing and the time back to
    the latest earlier crossing within ``tol`` of it (relative to the state's size), so that
    period-k orbits get their whole period. Raises InputError when the motion there is not
    periodic (within ``periods`` Sigma1 crossings)."""
    first = simulate(
        params, V, y0, transient, sample_rate=0, sections=False, rtol=1e-10, atol=1e-13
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
    options: ContinuationOptions,
    y0: ArrayLike | None = None,
    *,
    transient: float = 40.0,
    settings: OrbitSettings | None = None,
    stop: Callable[[], bool] | None = None,
) -> Iterator[OrbitPoint]:
    """The branch of periodic orbits through the attractor that the bogie reaches at the
    options' ``from_speed`` [m/s] from ``y0`` (a full state; None: the options' disturbance;
    see :func:`simulated_cycle`), continued first ``toward`` higher ("up") or lower ("down")
    speeds: a way onto branches that do not start at the Hopf point, such as the asymmetric
    cycles beyond the branch point D."""
    settings = settings or branch_settings(options)
    start = start_from_speed(params, options, y0, transient=transient, settings=settings)
    yield from follow_branch(start, settings, stop=stop, section=SECTIONS)


def start_from_speed(
    params: BogieParams,
    options: ContinuationOptions,
    y0: ArrayLike | None = None,
    *,
    transient: float = 40.0,
    settings: OrbitSettings | None = None,
) -> Start:
    """The first point of the branch through the attractor simulated at ``from_speed`` (see
    :func:`periodic_branch_from_speed`)."""
    speed = options.from_speed
    if speed is None:
        raise InputError("from_speed: a branch through a simulated attractor needs its speed")
    start = initial_state(options.disturbance) if y0 is None else y0
    x0, period = simulated_cycle(params, speed, start, transient=transient)
    # A second guess a little further on sets the direction: the two are corrected at their
    # speeds (the line between them is along the speed only).
    step = 0.1 if options.toward == "up" else -0.1
    return start_from_guess(
        BOGIE,
        params.to_vector(1.0),
        0,
        x0,
        period,
        speed,
        second=(x0, speed + step),
        state_scale=STATE_SCALE,
        mu_scale=1.0,
        settings=settings or branch_settings(options),
    )


def fold_of_cycles(
    params: BogieParams,
    options: ContinuationOptions,
    *,
    hopf: HopfPoint | None = None,
    settings: OrbitSettings | None = None,
) -> OrbitPoint:
    """The fold of cycles C (:func:`bogie.studies.branches.is_critical_fold`): the first turning
    point of the branch from the Hopf point at a minimum of the speed where the cycles change
    stability; above it hunting is possible (the nonlinear critical speed). The continuation
    stops there. Raises ConvergenceError if the branch leaves the options' ``[v_min, v_max]``
    or ends before such a fold."""
    for point in periodic_branch_from_hopf(params, options, hopf=hopf, settings=settings):
        if is_critical_fold(point):
            return point
    raise ConvergenceError(
        f"the branch from the Hopf point has no fold of cycles at a minimum of the speed in "
        f"[{options.v_min}, {options.v_max}] m/s"
    )
