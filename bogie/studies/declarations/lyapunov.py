"""Lyapunov: the k largest Lyapunov exponents at one speed, with their running estimates."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

from pydantic import Field, ValidationInfo, field_validator

from bogie.studies.declarations.analyze import lyapunov_lines
from bogie.studies.options import Disturbance, Integration, Seconds, Speed, initial_state
from bogie.studies.registry import (
    Cost,
    Record,
    Study,
    integration_cpu_seconds,
    lyapunov_cpu_seconds,
    register,
)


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


def records(options: LyapunovOptions) -> Iterator[Record]:
    from bogie.studies.analyze import lyapunov_exponents

    yield lyapunov_exponents(
        options.params.build(),
        options.speed,
        initial_state(options.disturbance),
        count=options.count,
        transient=options.transient,
        duration=options.duration,
        interval=options.interval,
        check=options.check,
        method=options.method,
        rtol=options.rtol,
        atol=options.atol,
    )


def document(options: LyapunovOptions, records: Sequence[Record]) -> Record:
    return dict(records[0]) if records else {"format": "bogie.lyapunov"}


def csv(options: LyapunovOptions, records: Sequence[Record]) -> str:
    if not records:
        return ""
    estimates = records[0]["lyapunov"]
    lines = [",".join(["time", *(f"lambda{k + 1}" for k in range(len(estimates["exponents"])))])]
    for time, row in zip(estimates["times"], estimates["running"], strict=True):
        lines.append(",".join([f"{time:.10g}", *(f"{v:.10g}" for v in row)]))
    return "\r\n".join(lines) + "\r\n"


def cost(options: LyapunovOptions, workers: int = 1) -> Cost:
    # The transient (again for the check's trajectories), then the tangent vectors.
    transient = options.transient * (1 + options.check)
    seconds = transient + options.duration * (1 + options.count + 2 * options.check)
    cpu = integration_cpu_seconds(options.speed, transient, options) + lyapunov_cpu_seconds(
        options.speed, options, options.count, options.duration, options.interval, options.check
    )
    # The running estimates: one row of ``count`` values per re-orthonormalisation.
    estimates = options.duration / options.interval * (options.count + 1) * (1 + options.check)
    return Cost(
        progress=1,
        simulated_seconds=seconds,
        seconds_field="duration",
        samples=estimates,
        samples_field="interval",
        samples_options="interval (longer) or duration",
        cpu_seconds=cpu,
    )


def summary(document: Record) -> str:
    return "\n".join([f"V = {document['speed']:g} m/s", *lyapunov_lines(document)])


STUDY = register(
    Study(
        name="lyapunov",
        title="the largest Lyapunov exponents at one speed",
        description=LyapunovOptions.__doc__ or "",
        options=LyapunovOptions,
        records=records,
        document=document,
        csv=csv,
        cost=cost,
        summary=summary,
        format="bogie.lyapunov",  # read as it is: lyapunov_exponents returns this document
    )
)
