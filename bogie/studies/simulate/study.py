"""Simulate: integrate the bogie at one speed and locate its Σ1/Σ2 crossings."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

from bogie.model.layout import STATE_NAMES
from bogie.studies.cost import integration_cpu_seconds
from bogie.studies.registry import Cost, Record, Study, register
from bogie.studies.simulate import SimulateOptions, simulation
from bogie.studies.simulate.format import SimulationDocument


def records(options: SimulateOptions) -> Iterator[Record]:
    yield simulation(options.params.build(), options).to_dict()


def document(options: SimulateOptions, records: Sequence[Record]) -> Record:
    return dict(records[0]) if records else {"format": "bogie.simulation"}


def from_document(document: Record) -> Any:
    """The :class:`SimulationResult` of the document; None for a job's without its record."""
    from bogie.studies.simulate import SimulationResult

    return SimulationResult.from_dict(document) if "version" in document else None


def csv(options: SimulateOptions, records: Sequence[Record]) -> str:
    lines = [",".join(["t", *STATE_NAMES])]
    if records:
        data = records[0]
        lines += [
            ",".join(f"{v:.12g}" for v in (t, *y))
            for t, y in zip(data["t"], data["y"], strict=True)
        ]
    return "\n".join(lines) + "\n"


def cost(options: SimulateOptions, workers: int = 1) -> Cost:
    sampled = options.t_end * options.sample_rate * len(STATE_NAMES)
    cpu = integration_cpu_seconds(options.speed, options.t_end, options, sampled)
    return Cost(
        progress=1,
        simulated_seconds=options.t_end,
        seconds_field="t_end",
        cpu_seconds=cpu,
        samples=sampled,
        samples_options="sample_rate or t_end",
    )


def summary(document: Record) -> str:
    crossings = document.get("crossings", {}).get("section", [])
    stats = document["stats"]
    final = ", ".join(
        f"{name}={value:.6g}"
        for name, value in zip(STATE_NAMES[:7], document["y_final"][:7], strict=True)
    )
    return "\n".join(
        [
            f"status: {document['status']} ({document['message']})",
            f"speed {document['speed']:g} m/s, {document['method']}, "
            f"rtol={document['rtol']:g}, atol={document['atol']:g}",
            f"final state at t = {document['t_final']:g} s: {final}",
            f"crossings: {crossings.count(1)} on Sigma1, {crossings.count(2)} on Sigma2",
            f"steps {stats['steps']}, rejected {stats['rejected_steps']}, rhs evaluations "
            f"{stats['rhs_evaluations']}, switching points {stats['switches_located']}",
        ]
    )


def _failed(document: Record) -> bool:
    return document.get("status") != "success"


STUDY = register(
    Study(
        name="simulate",
        rank=10,
        title="integrate the bogie at one speed",
        description=SimulateOptions.__doc__ or "",
        options=SimulateOptions,
        records=records,
        document=document,
        csv=csv,
        cost=cost,
        summary=summary,
        failed=_failed,
        record_model=SimulationDocument,  # (its one record is its document)
        document_model=SimulationDocument,
        from_document=from_document,
    )
)
