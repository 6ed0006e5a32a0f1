"""The bogie's stationary solution along the speed: eigenvalues, root locus, Hopf point (the
linear critical speed); ``shared/spec/figures.md`` view 2 and point A of view 1."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from bogie.dynamics.equilibria import (
    EquilibriumPoint,
    HopfPoint,
    first_lyapunov_coefficient,
    follow_equilibrium,
    locate_hopf,
)
from bogie.errors import InputError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE
from bogie.studies.sweep import speed_grid


def stationary_branch(
    params: BogieParams,
    v_start: float,
    v_end: float,
    dv: float,
    *,
    stop: Callable[[], bool] | None = None,
) -> Iterator[EquilibriumPoint]:
    """The zero solution (continued by Newton's method from 0) at ``v_start, v_start + dv, ...
    v_end`` [m/s]: one point per speed with all eigenvalues [1/s] and the critical pair."""
    speeds = speed_grid(v_start, v_end, dv)
    yield from follow_equilibrium(BOGIE, params.to_vector(1.0), 0, speeds.tolist(),
                                  np.zeros(BOGIE.dimension), stop=stop)  # fmt: skip


def hopf_point(params: BogieParams, v_min: float = 5.0, v_max: float = 300.0) -> HopfPoint:
    """The lowest speed [m/s] in ``[v_min, v_max]`` where the zero solution loses stability
    through a Hopf bifurcation, located to 1e-9 m/s, with the eigenvalue pair there."""
    if v_min <= 0:
        raise InputError(f"v_min must be > 0 m/s; got {v_min}")
    return locate_hopf(BOGIE, params.to_vector(1.0), 0, v_min, v_max,
                       np.zeros(BOGIE.dimension), scan_points=60)  # fmt: skip


def hopf_type(params: BogieParams, hopf: HopfPoint) -> tuple[str, float]:
    """("supercritical" or "subcritical", first Lyapunov coefficient l1) of the Hopf point."""
    l1 = first_lyapunov_coefficient(BOGIE, params.to_vector(hopf.value), hopf.state)
    return ("supercritical" if l1 < 0 else "subcritical"), l1


def hopf_record(params: BogieParams, hopf: HopfPoint) -> dict[str, Any]:
    """The Hopf point A as the first record of a continuation: ``{"type": "hopf", ...,
    "hopf_type", "l1"}``."""
    kind, l1 = hopf_type(params, hopf)
    return {"type": "hopf", **hopf.as_dict(), "hopf_type": kind, "l1": l1}


def stationary_records(
    params: BogieParams, v_start: float, v_end: float, dv: float, *,
    stop: Callable[[], bool] | None = None,
) -> Iterator[dict[str, Any]]:  # fmt: skip
    """The root locus as continuation records: ``{"type": "stationary", ...}`` per speed."""
    for point in stationary_branch(params, v_start, v_end, dv, stop=stop):
        yield {"type": "stationary", **point.as_dict()}
