"""Stationary: the Hopf point of the stationary solution (the linear critical speed), its
type, and the eigenvalues along the speed (the root locus)."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

from bogie.studies.cost import HOPF_CPU, STATIONARY_POINT_CPU
from bogie.studies.registry import Cost, ListedRecords, Record, Study, register
from bogie.studies.stationary import StationaryOptions
from bogie.studies.stationary.format import ContinuationDocument, ContinuationRecord


def stationary_part(options: Any, hopf: Any = None) -> Iterator[Record]:
    """The Hopf record (of ``hopf`` if given), then one record per speed of the root locus."""
    from bogie.studies.stationary import hopf_point, hopf_record, stationary_records

    params = options.params.build()
    yield hopf_record(params, hopf or hopf_point(params, options))
    yield from stationary_records(params, options)


def document(options: Any, records: Sequence[Record]) -> Record:
    from bogie.studies.branches import continuation_document

    return continuation_document(options.model_dump(mode="json"), records, options.params.build())


def _is_orbit(record: Record) -> bool:
    return record.get("type") == "orbit"


def _light(record: Record) -> Record:
    from bogie.studies.branches import light_orbit  # (the branches' module loads numba)

    return light_orbit(record)


# The document of this study and the continuation (bogie.studies.branches.FORMAT; that module
# loads numba).
FORMAT = "bogie.continuation"
# A continuation document lists its orbits (the stationary study's has none).
ORBITS = ListedRecords("branch_periodic", holds=_is_orbit, light=_light)


def csv(options: Any, records: Sequence[Record]) -> str:
    lines = ["speed,rightmost_real,critical_real,critical_imag,stable"]
    for r in records:
        if r.get("type") == "stationary":
            lines.append(
                f"{r['value']:.10g},{r['rightmost'][0]:.10g},{r['critical'][0]:.10g},"
                f"{r['critical'][1]:.10g},{r['stable']}"
            )
    return "\n".join(lines) + "\n"


def cost(options: StationaryOptions, workers: int = 1) -> Cost:
    points = options.locus_points()
    return Cost(
        progress=1 + points,
        grids={"locus_step": ("the root locus", points)},
        cpu_seconds=HOPF_CPU + points * STATIONARY_POINT_CPU,
        seconds_field="locus_step",
    )


def hopf_lines(record: Record) -> str:
    """The Hopf point as the CLI prints it."""
    if record["l1"] is not None:
        test = f"first Lyapunov coefficient l1 = {record['l1']:+.4g}"
    else:
        test = (
            f"the cycles of 0.1 mm lie at {record['cycle_slope'] * 1e-4:+.4g} m/s from it; "
            "the field is not smooth at the centre without the spin preload"
        )
    slope = record["crossing_speed"]
    return (
        f"Hopf point of the stationary solution: V = {record['value']:.9f} m/s\n"
        f"  eigenvalue pair {record['eigenvalue'][0]:+.3e} +- {record['frequency']:.6f}i 1/s "
        f"({record['frequency_hz']:.6f} Hz)\n"
        f"  d Re(lambda) / dV = {slope:+.6f} 1/m: "
        f"{'stability lost' if slope > 0 else 'stability gained'} as V rises\n"
        f"  type: {record['hopf_type']} ({test})"
    )


def note(record: Record) -> str | None:
    return hopf_lines(record) if record.get("type") == "hopf" else None


def figure(document: Record) -> Any:
    from bogie.studies.figures import root_locus_figure

    return root_locus_figure(document)


STUDY = register(
    Study(
        name="stationary",
        rank=50,
        title="the Hopf point and the root locus of the stationary solution",
        description=StationaryOptions.__doc__ or "",
        options=StationaryOptions,
        records=stationary_part,
        document=document,
        csv=csv,
        cost=cost,
        note=note,
        figure=figure,
        unit="points",
        # (read as it is: no result object holds a tree of branches)
        record_model=ContinuationRecord,
        document_model=ContinuationDocument,
        listed=ORBITS,
    )
)
