"""One simulation of the bogie at constant speed, with its Poincaré section crossings."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np
from numpy.typing import ArrayLike
from pydantic import Field

from bogie.dynamics.integration import Crossings, Section, StepStatistics, Trajectory, integrate
from bogie.errors import InputError
from bogie.model.equations import STATE_NAMES
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE, STATE_INDEX
from bogie.studies.options import (
    Disturbance,
    Flags,
    Integration,
    Speed,
    build_options,
    initial_state,
)

# Sigma1 / Sigma2 of docs/model.md section 8: dyt = 0, labelled by the sign of yt.
SECTIONS = Section.zero_of(BOGIE.dimension, STATE_INDEX["dyt"], side_index=STATE_INDEX["yt"])

FORMAT_VERSION = 1


class SimulateOptions(Integration):
    """Integrate the bogie at constant speed and locate its Sigma1/Sigma2 crossings."""

    speed: Speed
    t_end: float = Field(gt=0, le=1e5, description="simulated time [s]")
    disturbance: Disturbance = Field(
        {"yw1": 0.012}, description="initial state components, the rest zero [m, rad, m/s, rad/s]"
    )
    sample_rate: float = Field(
        100.0, ge=0, le=1e5, description="samples per second in the output, 0 for none [Hz]"
    )
    max_steps: int = Field(10_000_000, ge=1, le=10**9, description="most integration steps")
    locate_switches: Annotated[bool, Flags(negative="--no-switch-location")] = Field(
        True, description="cut steps at the flange kinks (off only for comparisons)"
    )


@dataclass(frozen=True)
class SimulationResult(Trajectory):
    """A bogie simulation: the :class:`bogie.dynamics.Trajectory` (samples ``t`` (m,) [s] and
    ``y`` (m, 14), the Sigma1/Sigma2 crossings with ``crossings.section`` 1 or 2, the end state,
    ``amplitudes`` (14,), the largest |y_i| at the step ends and crossings, ``status``, ``message``,
    step statistics) at speed ``speed`` [m/s] with ``params``, integrated with ``method`` at
    tolerances ``rtol`` and ``atol``."""

    speed: float
    params: BogieParams
    rtol: float
    atol: float

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (format ``bogie.simulation`` version ``FORMAT_VERSION``)."""
        return {
            "format": "bogie.simulation",
            "version": FORMAT_VERSION,
            "speed": self.speed,
            "params": self.params.model_dump(),
            "state_names": list(STATE_NAMES),
            "method": self.method,
            "rtol": self.rtol,
            "atol": self.atol,
            "status": self.status,
            "message": self.message,
            "t_final": self.t_final,
            "y_final": self.y_final.tolist(),
            "last_step": self.last_step,
            "stats": self.stats.as_dict(),
            "peaks": self.amplitudes.tolist(),  # (the format's name)
            "t": self.t.tolist(),
            "y": self.y.tolist(),
            "crossings": {
                "t": self.crossings.t.tolist(),
                "section": self.crossings.section.tolist(),
                "y": self.crossings.y.tolist(),
            },
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SimulationResult:
        """A result read back from the ``bogie.simulation`` JSON format (the inverse of
        :meth:`to_dict`; ``last_step`` is NaN in documents written before it was kept)."""
        if data.get("format") != "bogie.simulation" or data.get("version") != FORMAT_VERSION:
            raise InputError(
                f"not a bogie.simulation version {FORMAT_VERSION} document: format "
                f"{data.get('format')!r}, version {data.get('version')!r}"
            )
        n = len(data["state_names"])

        def rows(values: list[list[float]]) -> np.ndarray:
            return np.asarray(values, dtype=np.float64).reshape(-1, n)

        crossings = data["crossings"]
        return cls(
            t=np.asarray(data["t"], dtype=np.float64),
            y=rows(data["y"]),
            crossings=Crossings(
                np.asarray(crossings["t"], dtype=np.float64),
                rows(crossings["y"]),
                np.asarray(crossings["section"], dtype=np.int8),
            ),
            t_final=float(data["t_final"]),
            y_final=np.asarray(data["y_final"], dtype=np.float64),
            last_step=math.nan if data.get("last_step") is None else float(data["last_step"]),
            method=data["method"],
            amplitudes=np.asarray(data["peaks"], dtype=np.float64),
            status=data["status"],
            message=data["message"],
            stats=StepStatistics(**data["stats"]),
            speed=float(data["speed"]),
            params=BogieParams(**data["params"]),
            rtol=float(data["rtol"]),
            atol=float(data["atol"]),
        )


def simulation(
    params: BogieParams,
    options: SimulateOptions,
    y0: ArrayLike | None = None,
    *,
    sections: bool = True,
) -> SimulationResult:
    """Integrate the bogie as ``options`` say (speed, time, integrator, sampling) from ``y0``
    (14,), a full state (None: the options' disturbance).

    Samples the state at ``options.sample_rate`` [Hz] (0: no samples) and locates the
    crossings of Sigma1/Sigma2 (``dyt = 0``, split by the sign of ``yt``; ``sections``: False
    for none) on the dense output. Misuse (bad parameters, a bad ``y0``) raises a
    :class:`bogie.errors.BogieError`; a numerical failure returns ``status != "success"``.
    """
    if not isinstance(params, BogieParams):
        raise InputError(f"params must be BogieParams; got {type(params).__name__}")
    trajectory = integrate(
        BOGIE,
        params.to_vector(options.speed),
        initial_state(options.disturbance) if y0 is None else y0,
        options.t_end,
        method=options.method,
        rtol=options.rtol,
        atol=options.atol,
        sample_rate=options.sample_rate or None,
        section=SECTIONS if sections else None,
        locate_switches=options.locate_switches,
        max_steps=options.max_steps,
    )
    return SimulationResult.extended(
        trajectory, speed=options.speed, params=params, rtol=options.rtol, atol=options.atol
    )


def simulate(
    params: BogieParams,
    V: float,
    y0: ArrayLike,
    t_end: float,
    *,
    sections: bool = True,
    **settings: Any,
) -> SimulationResult:
    """Integrate the bogie at speed ``V`` [m/s] from ``y0`` (14,) over ``[0, t_end]`` [s]: the
    keyword form of :func:`simulation`. ``settings`` are :class:`SimulateOptions`' fields by
    name (``method``, ``rtol``, ``atol``, ``sample_rate`` [Hz] (0: no samples),
    ``locate_switches``, ``max_steps``), the omitted ones its defaults; a bad one, or a bad
    ``V`` (the field ``speed``) or ``t_end``, is an :class:`bogie.errors.InputError` naming it.
    """
    if "disturbance" in settings:  # (``y0`` is the initial state here)
        raise InputError("simulate takes its initial state as y0, not as a disturbance")
    options = build_options(SimulateOptions, speed=V, t_end=t_end, **settings)
    return simulation(params, options, y0, sections=sections)
