"""Lyapunov: the k largest Lyapunov exponents at one speed, with their running estimates."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

from bogie.studies.analyze.study import lyapunov_lines
from bogie.studies.cost import integration_cpu_seconds, lyapunov_cpu_seconds
from bogie.studies.lyapunov import CLASSIFIED_SECONDS, LyapunovOptions, lyapunov_exponents
from bogie.studies.lyapunov.format import LyapunovDocument
from bogie.studies.registry import Cost, Record, Study, register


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
    # The classified motion (its transient, then up to CLASSIFIED_SECONDS), the transient
    # again (and for the check's trajectories), then the tangent vectors.
    classified = options.transient + min(options.duration, CLASSIFIED_SECONDS)
    transient = options.transient * (1 + options.check)
    seconds = classified + transient + options.duration * (1 + options.count + 2 * options.check)
    cpu = integration_cpu_seconds(
        options.speed, classified + transient, options
    ) + lyapunov_cpu_seconds(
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
    classification = document.get("classification")  # (documents made before it was kept)
    motion = f": {classification['label']}" if classification else ""
    return "\n".join([f"V = {document['speed']:g} m/s{motion}", *lyapunov_lines(document)])


STUDY = register(
    Study(
        name="lyapunov",
        rank=40,
        title="the largest Lyapunov exponents at one speed",
        description=LyapunovOptions.__doc__ or "",
        options=LyapunovOptions,
        records=records,
        document=document,
        csv=csv,
        cost=cost,
        summary=summary,
        # (its one record is its document; read as it is: lyapunov_exponents returns it)
        record_model=LyapunovDocument,
        document_model=LyapunovDocument,
    )
)
