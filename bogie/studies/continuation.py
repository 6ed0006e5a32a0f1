"""Continuation of the bogie's hunting cycles from the Hopf point of the stationary solution:
the branch of periodic orbits with Floquet multipliers, its folds (the fold of cycles C is the
nonlinear critical speed), period doublings and Neimark-Sacker points (views 1 and 3)."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from bogie.dynamics.equilibria import HopfPoint
from bogie.dynamics.periodic import OrbitPoint, OrbitSettings, continue_orbits, cycle_from_hopf
from bogie.errors import ConvergenceError, InputError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE
from bogie.studies.stationary import hopf_point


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
    # Newton's tolerance well above the integration error: near a branch point the corrector's
    # matrix is ill-conditioned and amplifies that error.
    settings = settings or OrbitSettings(rtol=1e-10, atol=1e-13, newton_tol=1e-8, ds=0.2,
                                         ds_max=2.0, max_points=600, mu_min=v_min,
                                         mu_max=v_max)  # fmt: skip
    yield from continue_orbits(
        BOGIE, params.to_vector(1.0), 0, amplitude * unit, period, hopf.value,
        second=(1.5 * amplitude * unit, hopf.value), state_scale=1e-3, mu_scale=1.0,
        settings=settings, stop=stop,
    )  # fmt: skip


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
