"""Sweep: follow the attractor over a speed range, collect its Σ1/Σ2 points and classify the
motion at each speed (the resultant bifurcation diagram)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import asdict, replace
from typing import Any

import numpy as np

from bogie.dynamics.classify import ClassifyOptions
from bogie.dynamics.executors import Executor
from bogie.dynamics.sweep import (
    SweepRecord,
    chunk_count,
    plan_chunks,
    refine_transitions,
    sweep_values,
)
from bogie.studies.cost import (
    REFINED_CHANGES,
    REFINED_SPEED_COST,
    SWEEP_RECORD_VALUES,
    cpu_seconds_per_second,
    crossings_per_second,
)
from bogie.studies.registry import Cost, ListedRecords, Record, Study, register
from bogie.studies.sweep import (
    FORMAT_VERSION,
    SweepOptions,
    SweepResult,
    bogie_sweep_spec,
    light_record,
    record_from_dict,
    record_to_dict,
)
from bogie.studies.sweep.format import SweepDocument, SweepRecordEntry


def run(options: SweepOptions, executor: Executor, done: Sequence[Record]) -> Iterator[Record]:
    """The grid's records (in parallel chunks on the executor), then the refinement's. A
    resumed sweep continues each direction after its stored records, warm-started from the
    last one's final state; the refinement is recomputed from the grid's records (it is
    deterministic given them) and its stored records are skipped."""
    base = bogie_sweep_spec(options.params.build(), options)
    grid, keep = options.grid(), tuple(options.keep)
    stored_grid = [r for r in done if not r.get("refined")]
    computed: list[SweepRecord] = [record_from_dict(r, keep) for r in stored_grid]
    if not done:  # both directions at once (in parallel on a pool)
        for record in sweep_values(
            base, grid, options.direction, executor=executor, warmup=options.warmup
        ):
            computed.append(record)
            yield record_to_dict(record, keep)
    directions = ["up", "down"] if options.direction == "both" else [options.direction]
    for name in directions if done else []:
        stored = [r for r in stored_grid if r["direction"] == name]
        remaining = sorted(grid, reverse=(name == "down"))[len(stored) :]
        if not remaining:
            continue
        resumed = base
        if stored and options.warm_start and stored[-1]["status"] == "success":
            carried = stored[-1].get("carried_state", stored[-1]["final_state"])
            resumed = replace(base, disturbance=np.array(carried))
        for record in sweep_values(
            resumed, remaining, name, executor=executor, warmup=options.warmup
        ):
            record = replace(record, index=record.index + len(stored))
            computed.append(record)
            yield record_to_dict(record, keep)
    if options.refine is not None:
        skip = len(done) - len(stored_grid)
        refined = refine_transitions(base, computed, options.refine, executor=executor)
        for record in itertools.islice(refined, skip, None):
            yield record_to_dict(record, keep)


def result(options: SweepOptions, records: Sequence[Record]) -> SweepResult:
    return SweepResult.from_dict(
        {
            "format": "bogie.sweep",
            "version": FORMAT_VERSION,
            "params": options.params.build().model_dump(),
            # The thresholds used, all of them (the request names only those it changes).
            "settings": {
                **options.model_dump(mode="json"),
                "classify": asdict(ClassifyOptions.from_values(options.classify)),
            },
            "components": list(options.keep),
            "records": list(records),
        }
    )


def document(options: SweepOptions, records: Sequence[Record]) -> Record:
    return result(options, records).to_dict()


def entry(options: SweepOptions, record: Record) -> Record:
    """A stored record as the document lists it."""
    components = tuple(options.keep)
    return record_to_dict(record_from_dict(record, components), components)


def csv(options: SweepOptions, records: Sequence[Record]) -> str:
    return result(options, records).to_csv()


def cost(options: SweepOptions, workers: int = 1) -> Cost:
    grid = options.grid()
    directions = 2 if options.direction == "both" else 1
    speeds = len(grid) * directions
    per_speed = options.transient + options.record
    # Each chunk after a path's first runs ``warmup`` speeds before its own, then, on a warm
    # path, its first speed again (its seam; a chaotic seam all of them); as many down.
    chunks = plan_chunks(grid, chunk_count(workers, directions), options.warmup)
    seam = 1 if options.warm_start else 0
    warmup = [v for chunk in chunks[1:] for v in chunk.values[: chunk.warmup + seam]]
    # Each change of classification located by bisection to the width ``refine``.
    halvings = math.ceil(math.log2(abs(options.dv) / options.refine)) if options.refine else 0
    refined = min(REFINED_CHANGES, len(grid) - 1) * max(halvings, 0)  # per direction
    one = [per_speed * cpu_seconds_per_second(v, options) for v in grid]
    cpu = directions * (
        sum(one)
        + per_speed * sum(cpu_seconds_per_second(v, options) for v in warmup)
        + refined * REFINED_SPEED_COST * sum(one) / len(grid)
    )
    # Stored: each record's section points (of the kept components) and its other values.
    points = [options.record * crossings_per_second(v) * len(options.keep) for v in grid]
    samples = directions * (
        sum(points)
        + refined * sum(points) / len(grid)
        + (len(grid) + refined) * SWEEP_RECORD_VALUES
    )
    return Cost(
        progress=speeds + math.ceil(directions * refined),
        simulated_seconds=speeds * per_speed,
        grids={"dv": ("the sweep", speeds)},
        cpu_seconds=cpu,
        samples=samples,
        samples_field="record",
        samples_options="record, keep, dv or refine",
    )


def summary(document: Record) -> str:
    result = SweepResult.from_dict(document)
    lines = []
    for direction in ("up", "down"):
        spans = result.ranges(direction)
        if not spans:
            continue
        lines.append(f"{direction} sweep:")
        lines += [f"  {a:8.3f} .. {b:8.3f} m/s  {label}" for a, b, label in spans]
        for t in result.transitions().get(direction, []):
            lines.append(f"  transition {t.before:.10g} -> {t.after:.10g} m/s: {t.label}")
        chunks = [c for c in result.chunks() if c["direction"] == direction]
        if len(chunks) > 1:
            lines.append(
                "  parallel chunks from "
                + ", ".join(
                    f"{c['first_speed']:g} m/s ({c['recomputed']} of {c['speeds']} recomputed)"
                    for c in chunks
                )
            )
    failed = [r for r in result.records if not r.success]
    if failed:
        lines.append(
            f"{len(failed)} speeds failed, first at {failed[0].value:g} m/s: {failed[0].message}"
        )
    return "\n".join(lines)


def note(record: Record) -> str | None:
    if record.get("refined"):
        return f"refine: {record['speed']:.6f} m/s: {record['classification']['label']}"
    return None


def failed(document: Record) -> bool:
    return any(r["status"] != "success" for r in document["records"])


def figure(document: Record) -> Any:
    from bogie.studies.figures import resultant_diagram

    return resultant_diagram(SweepResult.from_dict(document))


STUDY = register(
    Study(
        name="sweep",
        rank=20,
        title="sweep the speed and build the resultant bifurcation diagram",
        description=SweepOptions.__doc__ or "",
        options=SweepOptions,
        custom_run=run,
        document=document,
        csv=csv,
        cost=cost,
        summary=summary,
        note=note,
        failed=failed,
        figure=figure,
        unit="speeds",
        counts=lambda record: not record.get("refined"),
        record_model=SweepRecordEntry,
        document_model=SweepDocument,
        from_document=SweepResult.from_dict,
        listed=ListedRecords("records", light=light_record, entry=entry),
    )
)
