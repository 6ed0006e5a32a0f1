"""The Lyapunov exponents at one speed: the k largest (Benettin's method with QR
re-orthonormalisation), with their running estimates, beside the motion they were averaged on.

JSON format ``bogie.lyapunov`` version 1: as :mod:`bogie.studies.lyapunov.format` declares it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pydantic import Field, ValidationInfo, field_validator

from bogie.dynamics.analysis import record_attractor
from bogie.dynamics.lyapunov import lyapunov_spectrum, maximal_exponent_two_trajectories
from bogie.errors import InputError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE, STATE_INDEX
from bogie.studies.options import (
    CHECK_ATOL,
    CHECK_RTOL,
    Disturbance,
    Integration,
    Seconds,
    Speed,
    initial_state,
)
from bogie.studies.simulate import SECTIONS
from bogie.studies.sweep import DEFAULT_KEEP

# The seconds after the transient a Lyapunov study classifies the motion over [s] (a sweep's
# recording: enough Sigma1 points for the classifier's periods).
CLASSIFIED_SECONDS = 30.0


class LyapunovOptions(Integration):
    """The k largest Lyapunov exponents at one speed (Benettin's method with QR
    re-orthonormalisation), with their running estimates."""

    speed: Speed = Field(json_schema_extra={"example": 125.0})
    count: int = Field(3, ge=1, le=14, description="number of exponents")
    transient: Seconds = Field(20.0, description="discarded time [s]")
    duration: float = Field(100.0, gt=0, le=1e5, description="averaging time [s]")
    interval: float = Field(0.5, gt=0, le=100, description="re-orthonormalisation interval [s]")

    @field_validator("interval")
    @classmethod
    def _within_duration(cls, interval: float, info: ValidationInfo) -> float:
        duration = info.data.get("duration")
        if duration is not None and interval > duration:
            raise ValueError(f"interval ({interval} s) must not exceed duration ({duration} s)")
        return interval

    disturbance: Disturbance = Field(
        {"yw1": 0.012}, description="initial state components, the rest zero [m, rad, m/s, rad/s]"
    )
    check: bool = Field(False, description="also the largest exponent from two trajectories")


def _checked(params: BogieParams) -> None:
    if not isinstance(params, BogieParams):
        raise InputError(f"params must be BogieParams; got {type(params).__name__}")


def lyapunov_exponents(
    params: BogieParams, options: LyapunovOptions, y0: ArrayLike | None = None
) -> dict[str, Any]:
    """The ``count`` largest Lyapunov exponents [1/s] at ``options.speed`` [m/s] from ``y0``
    (a full state; None: the options' disturbance) over ``duration`` seconds after a
    ``transient``, re-orthonormalised every ``interval`` (``check``: also the largest from two
    nearby trajectories), as the JSON document ``bogie.lyapunov`` version 1: ``{"format",
    "version", "speed", "params", "settings", "classification": {...}, "lyapunov": {...},
    "lyapunov_check": {...} | null}`` (entries as in ``bogie.analysis``). The classification
    is the motion's over the first CLASSIFIED_SECONDS of the average (at most its duration),
    so that each exponent is read beside what it was averaged on (a positive one on periodic
    motion is a chaotic transient, or too short an average)."""
    _checked(params)
    start = np.array(initial_state(options.disturbance) if y0 is None else y0, dtype=np.float64)
    p = params.to_vector(options.speed)
    integrator = options.integrator()
    motion = record_attractor(
        BOGIE,
        p,
        start,
        transient=options.transient,
        record=min(options.duration, CLASSIFIED_SECONDS),
        section=SECTIONS,
        keep=tuple(STATE_INDEX[name] for name in DEFAULT_KEEP),
        sample_rate=None,
        **integrator,
    )
    exponents = lyapunov_spectrum(
        BOGIE,
        p,
        start,
        count=options.count,
        duration=options.duration,
        interval=options.interval,
        transient=options.transient,
        **integrator,
    )
    second = None
    if options.check:
        second = maximal_exponent_two_trajectories(
            BOGIE,
            p,
            start,
            duration=options.duration,
            interval=options.interval,
            transient=options.transient,
            method=options.method,
            rtol=min(options.rtol, CHECK_RTOL),
            atol=min(options.atol, CHECK_ATOL),
        )
    settings = {
        "count": options.count,
        "transient": options.transient,
        "duration": options.duration,
        "interval": options.interval,
        "check": options.check,
        "initial_state": start.tolist(),
        **integrator,
    }
    return {
        "format": "bogie.lyapunov",
        "version": 1,
        "speed": options.speed,
        "params": params.model_dump(),
        "settings": settings,
        "classification": motion.classification.as_dict(),
        "lyapunov": exponents.as_dict(),
        "lyapunov_check": second.as_dict() if second else None,
    }
