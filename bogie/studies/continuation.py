"""Continuation of the bogie's hunting cycles from the Hopf point of the stationary solution:
the branch of periodic orbits with Floquet multipliers, its folds (the fold of cycles C is the
nonlinear critical speed), period doublings and Neimark-Sacker points (views 1 and 3)."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.equilibria import HopfPoint
from bogie.dynamics.periodic import OrbitPoint, OrbitSettings, continue_orbits, cycle_from_hopf
from bogie.errors import ConvergenceError, InputError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE, state
from bogie.studies.simulate import simulate
from bogie.studies.stationary import hopf_point


def branch_settings(
    v_min: float, v_max: float, max_points: int = 600, rtol: float = 1e-10, atol: float = 1e-13
) -> OrbitSettings:
    """The continuation settings of the bogie's branches within ``[v_min, v_max]`` [m/s]."""
    # Newton's tolerance well above the integration error: near a branch point the corrector's
    # matrix is ill-conditioned and amplifies that error.
    return OrbitSettings(
        rtol=rtol,
        atol=atol,
        newton_tol=1e-8,
        ds=0.2,
        ds_max=2.0,
        max_points=max_points,
        mu_min=v_min,
        mu_max=v_max,
    )


def periodic_branch_from_hopf(
    params: BogieParams,
    *,
    v_min: float = 40.0,
    v_max: float = 140.0,
    amplitude: float = 3e-4,
    hopf: HopfPoint | None = None,
    settings: OrbitSettings | None = None,
    stop: Callable[[], bool] | None = None,
) -> Iterator[OrbitPoint]:
    """The branch of periodic orbits born at the Hopf point, one point per continuation step,
    until it leaves ``[v_min, v_max]`` [m/s] or ``settings.max_points`` are produced.

    It starts from two small cycles of the linearisation (largest displacement ``amplitude``
    and 1.5 times that [m]); their corrections fix the direction. A continuation that cannot go
    on raises :class:`bogie.errors.ConvergenceError` after the points it produced.
    """
    if not 0 < amplitude < 5e-3:
        raise InputError(f"amplitude must be in (0, 5 mm); got {amplitude}")
    hopf = hopf or hopf_point(params, v_min, v_max)
    p = params.to_vector(hopf.value)
    direction, period = cycle_from_hopf(BOGIE, p, np.zeros(BOGIE.dimension), 1.0)
    unit = direction / np.abs(direction[:7]).max()  # largest displacement 1 m
    settings = settings or branch_settings(v_min, v_max)
    yield from continue_orbits(
        BOGIE, params.to_vector(1.0), 0, amplitude * unit, period, hopf.value,
        second=(1.5 * amplitude * unit, hopf.value), state_scale=1e-3, mu_scale=1.0,
        settings=settings, stop=stop,
    )  # fmt: skip


def simulated_cycle(
    params: BogieParams, V: float, y0: ArrayLike | None = None, *, transient: float = 40.0,
    periods: int = 16, tol: float = 1e-4,
) -> tuple[NDArray[np.float64], float]:  # fmt: skip
    """A point of the periodic attractor reached at speed ``V`` [m/s] from ``y0`` (default
    ``yw1 = 12 mm``) after ``transient`` seconds, and its period [s]: the last Sigma1 crossing
    and the time back to the latest earlier crossing within ``tol`` of it (relative to the
    state's size), so that period-k orbits get their whole period. Raises InputError when the
    motion there is not periodic (within ``periods`` Sigma1 crossings)."""
    start = state(yw1=0.012) if y0 is None else np.asarray(y0, dtype=np.float64)
    first = simulate(params, V, start, transient, sample_rate=None, sections=False,
                     rtol=1e-10, atol=1e-13)  # fmt: skip
    if not first.success:
        raise InputError(f"the transient at {V} m/s failed: {first.message}")
    # Long enough for `periods` cycles of the slowest hunting (about 1 Hz).
    run = simulate(params, V, first.y_final, float(periods), sample_rate=None, rtol=1e-10,
                   atol=1e-13)  # fmt: skip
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
    if toward not in ("up", "down"):
        raise InputError(f"toward must be 'up' or 'down'; got {toward!r}")
    x0, period = simulated_cycle(params, V, y0, transient=transient)
    settings = settings or branch_settings(v_min, v_max)
    # A second guess a little further on sets the direction: the two are corrected at their
    # speeds (the line between them is along the speed only).
    step = 0.1 if toward == "up" else -0.1
    yield from continue_orbits(BOGIE, params.to_vector(1.0), 0, x0, period, float(V),
                               second=(x0, float(V) + step), state_scale=1e-3, mu_scale=1.0,
                               settings=settings, stop=stop)  # fmt: skip


def fold_of_cycles(
    params: BogieParams,
    *,
    v_min: float = 40.0,
    v_max: float = 140.0,
    hopf: HopfPoint | None = None,
    settings: OrbitSettings | None = None,
) -> OrbitPoint:
    """The fold of cycles C: the lowest-speed turning point of the branch from the Hopf point,
    where hunting first becomes possible (the nonlinear critical speed). The continuation runs
    only until the branch has turned up again after it. Raises ConvergenceError if the branch
    leaves ``[v_min, v_max]`` or ends before a fold that is a minimum of the speed."""
    previous: OrbitPoint | None = None
    fold: tuple[OrbitPoint, OrbitPoint] | None = None  # (the point before it, the fold)
    for point in periodic_branch_from_hopf(params, v_min=v_min, v_max=v_max, hopf=hopf,
                                           settings=settings):  # fmt: skip
        if fold is not None:
            before, candidate = fold
            if before.value > candidate.value < point.value:
                return candidate  # the speed turned up: a minimum
            fold = None
        if point.label and "fold" in point.label and previous is not None:
            fold = (previous, point)
        previous = point
    raise ConvergenceError(
        f"the branch from the Hopf point has no fold of cycles at a minimum of the speed in "
        f"[{v_min}, {v_max}] m/s"
    )
