"""The bogie's stationary solution along the speed: eigenvalues, root locus, Hopf point (the
linear critical speed); view 2 and point A of view 1 of ``docs/figures.md``."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np
from pydantic import Field, ValidationInfo, field_validator

from bogie.dynamics.equilibria import (
    EquilibriumPoint,
    HopfPoint,
    first_lyapunov_coefficient,
    follow_equilibrium,
    locate_hopf,
)
from bogie.dynamics.orbits import OrbitSettings
from bogie.dynamics.point_curves import hopf_cycle_slope
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE
from bogie.studies.options import Flags, Speed, StudyOptions, above_v_min, core_rule, form
from bogie.studies.sweep import speed_grid


class StationaryOptions(StudyOptions):
    """Locate the Hopf point of the stationary solution (the linear critical speed) and its
    type, and the eigenvalues of the stationary solution along the speed (root locus)."""

    v_min: Speed = Field(
        40.0, description="lowest speed [m/s]", json_schema_extra=form("from [m/s]", 1)
    )
    v_max: Speed = Field(
        140.0, description="highest speed [m/s]", json_schema_extra=form("to [m/s]", 1)
    )
    locus_step: Annotated[float, Flags(aliases=("--step",))] = Field(
        1.0,
        gt=0,
        le=100,
        description="speed step of the root locus of the zero solution [m/s]",
        json_schema_extra=form("locus step [m/s]", 2),
    )

    @field_validator("v_max")
    @classmethod
    def _range(cls, v_max: float, info: ValidationInfo) -> float:
        return above_v_min(v_max, info)

    @field_validator("locus_step")
    @classmethod
    def _grid(cls, step: float, info: ValidationInfo) -> float:
        v_min, v_max = info.data.get("v_min"), info.data.get("v_max")
        if v_min is not None and v_max is not None:
            core_rule(speed_grid, v_min, v_max, step)
        return step

    def locus_points(self) -> int:
        return int(speed_grid(self.v_min, self.v_max, self.locus_step).size)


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
    yield from follow_equilibrium(
        BOGIE, params.to_vector(1.0), 0, speeds.tolist(), np.zeros(BOGIE.dimension), stop=stop
    )


def hopf_point(params: BogieParams, options: StationaryOptions) -> HopfPoint:
    """The lowest speed [m/s] in the options' ``[v_min, v_max]`` where the zero solution loses
    stability through a Hopf bifurcation, located to 1e-9 m/s, with the eigenvalue pair there."""
    return locate_hopf(
        BOGIE,
        params.to_vector(1.0),
        0,
        options.v_min,
        options.v_max,
        np.zeros(BOGIE.dimension),
        scan_points=60,
    )


@dataclass(frozen=True)
class HopfType:
    """Whether the cycles born at a Hopf point are stable (``"supercritical"``: they exist
    above it) or unstable (``"subcritical"``: below it), and the test that says so.

    ``l1``: the first Lyapunov coefficient, where the field is smooth at the centre (with the
    spin preload); its sign decides. ``cycle_slope`` [m/s per m]: (V - V_A) / A of the cycle of
    largest displacement A = 0.1 mm, corrected by shooting; it decides where the field is not
    smooth at the centre (without the spin preload the creep forces there grow like |F| F, the
    cycles' speed like their size, and l1 is undefined)."""

    kind: str
    l1: float | None
    cycle_slope: float

    @property
    def test(self) -> str:
        return "first Lyapunov coefficient" if self.l1 is not None else "cycle direction"


def hopf_type(params: BogieParams, hopf: HopfPoint) -> HopfType:
    """The type of the Hopf point (see :class:`HopfType`)."""
    p = params.to_vector(hopf.value)
    slope = hopf_cycle_slope(
        BOGIE,
        p,
        0,
        hopf.value,
        hopf.state,
        OrbitSettings(rtol=1e-10, atol=1e-13, newton_tol=1e-9),
        size=1e-4,
        state_scale=1e-3,
        measured=7,  # (the displacements)
        frequency=hopf.frequency,
    )
    if params.spin_preload:
        l1 = first_lyapunov_coefficient(BOGIE, p, hopf.state, frequency=hopf.frequency)
        return HopfType("supercritical" if l1 < 0 else "subcritical", l1, slope)
    return HopfType("supercritical" if slope > 0 else "subcritical", None, slope)


def hopf_record(params: BogieParams, hopf: HopfPoint) -> dict[str, Any]:
    """The Hopf point A as the first record of a continuation: ``{"type": "hopf", ...,
    "hopf_type", "hopf_test", "l1", "cycle_slope"}`` (see :class:`HopfType`)."""
    found = hopf_type(params, hopf)
    return {
        "type": "hopf",
        **hopf.as_dict(),
        "hopf_type": found.kind,
        "hopf_test": found.test,
        "l1": found.l1,
        "cycle_slope": found.cycle_slope,
    }


def stationary_records(
    params: BogieParams, options: StationaryOptions, *, stop: Callable[[], bool] | None = None
) -> Iterator[dict[str, Any]]:
    """The root locus of the options (``v_min`` to ``v_max`` in steps of ``locus_step``) as
    continuation records: ``{"type": "stationary", ...}`` per speed."""
    for point in stationary_branch(
        params, options.v_min, options.v_max, options.locus_step, stop=stop
    ):
        yield {"type": "stationary", **point.as_dict()}
