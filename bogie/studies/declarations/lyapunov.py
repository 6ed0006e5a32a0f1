"""Lyapunov: the k largest Lyapunov exponents at one speed, with their running estimates."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

from bogie.studies.analyze import LyapunovOptions, lyapunov_exponents
from bogie.studies.declarations.analyze import lyapunov_lines
from bogie.studies.registry import (
    Cost,
    Record,
    Study,
    integration_cpu_seconds,
    lyapunov_cpu_seconds,
    register,
)


def records(options: LyapunovOptions) -> Iterator[Record]:
    yield lyapunov_exponents(options.params.build(), options)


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
