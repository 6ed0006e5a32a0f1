"""Basin: the basins of attraction at one speed over two initial components."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

from bogie.dynamics.executors import Executor
from bogie.studies.attractors.study import SETTLE_SECONDS
from bogie.studies.basin import BasinOptions, basin_counts, basin_records
from bogie.studies.basin.format import BasinDocument, BasinRecord
from bogie.studies.cost import cpu_seconds_per_second
from bogie.studies.registry import Cost, Record, Study, register


def run(options: BasinOptions, executor: Executor, done: Sequence[Record]) -> Iterator[Record]:
    return basin_records(options.params.build(), options, executor, done)


def document(options: BasinOptions, records: Sequence[Record]) -> Record:
    rows = sorted((r for r in records if r["type"] == "basin_row"), key=lambda r: r["row"])
    attractors = [dict(r) for r in records if r["type"] == "basin_attractor"]
    counts = basin_counts(rows)
    cells = sum(counts.values()) or 1
    return {
        "format": "bogie.basin",
        "version": 1,
        "params": options.params.build().model_dump(),
        "settings": options.model_dump(mode="json"),
        "speed": options.speed,
        "x": {"component": options.x, "values": options.axis("x")},
        "y": {"component": options.y, "values": options.axis("y")},
        "attractors": attractors,
        "cells": [r["cells"] for r in rows],
        "fractions": {a["name"]: counts.get(a["name"], 0) / cells for a in attractors},
        "unresolved": counts.get(None, 0) / cells,
    }


def csv(options: BasinOptions, records: Sequence[Record]) -> str:
    labels = {r["name"]: r["label"] for r in records if r["type"] == "basin_attractor"}
    xs = options.axis("x")
    lines = [f"{options.x},{options.y},attractor,label"]
    for row in sorted((r for r in records if r["type"] == "basin_row"), key=lambda r: r["row"]):
        for x, cell in zip(xs, row["cells"], strict=True):
            name = cell or "unresolved"
            lines.append(f'{x:.10g},{row["y"]:.10g},{name},"{labels.get(cell, "unresolved")}"')
    return "\r\n".join(lines) + "\r\n"


def cost(options: BasinOptions, workers: int = 1) -> Cost:
    cells = options.resolution**2
    per_cell = min(SETTLE_SECONDS, options.budget)
    return Cost(
        progress=options.resolution,
        simulated_seconds=cells * per_cell,
        seconds_field="budget",
        cpu_seconds=cells * per_cell * cpu_seconds_per_second(options.speed, options),
    )


def note(record: Record) -> str | None:
    if record["type"] == "basin_attractor":
        return f"{record['name']}: {record['label']}"
    return None


def summary(document: Record) -> str:
    lines = [
        f"{len(document['cells'])} rows of {len(document['x']['values'])} cells at "
        f"{document['speed']:g} m/s"
    ]
    for attractor in document["attractors"]:
        share = document["fractions"][attractor["name"]]
        lines.append(f"  {attractor['name']} ({attractor['label']}): {100 * share:.1f}% of cells")
    if document["unresolved"]:
        lines.append(f"  unresolved: {100 * document['unresolved']:.1f}% of cells")
    return "\n".join(lines)


def figure(document: Record) -> Any:
    """View 15 of docs/figures.md: each cell of the grid in its attractor's colour."""
    import plotly.graph_objects as go

    from bogie.studies.figure_style import ATTRACTOR_COLOURS, AXIS_NUMBERS, OTHER_BRANCH_COLOUR

    attractors = document["attractors"]
    names = [a["name"] for a in attractors]
    colours = [OTHER_BRANCH_COLOUR] + [
        ATTRACTOR_COLOURS[k % len(ATTRACTOR_COLOURS)] for k in range(len(names))
    ]
    count = len(colours)
    scale = [[edge / count, colour] for k, colour in enumerate(colours) for edge in (k, k + 1)]
    index = {name: k + 1 for k, name in enumerate(names)}
    labels = {a["name"]: f"{a['name']}: {a['label']}" for a in attractors}
    made = go.Figure(
        go.Heatmap(
            x=document["x"]["values"],
            y=document["y"]["values"][: len(document["cells"])],
            z=[[index.get(cell, 0) for cell in row] for row in document["cells"]],
            text=[[labels.get(cell, "unresolved") for cell in row] for row in document["cells"]],
            hovertemplate="%{text}<br>%{x:.4g}, %{y:.4g}<extra></extra>",
            zmin=-0.5,
            zmax=count - 0.5,
            colorscale=scale,
            colorbar={
                "tickvals": list(range(count)),
                "ticktext": ["unresolved", *(labels[n] for n in names)],
            },
        )
    )
    made.update_layout(
        title=f"Basins of attraction at {document['speed']:g} m/s",
        xaxis={"title": f"{document['x']['component']} at the start", **AXIS_NUMBERS},
        yaxis={"title": f"{document['y']['component']} at the start", **AXIS_NUMBERS},
    )
    return made


STUDY = register(
    Study(
        name="basin",
        rank=100,
        title="the basins of attraction at one speed over two initial components",
        description=BasinOptions.__doc__ or "",
        options=BasinOptions,
        custom_run=run,
        document=document,
        csv=csv,
        cost=cost,
        summary=summary,
        note=note,
        figure=figure,
        unit="rows",
        counts=lambda record: record["type"] == "basin_row",
        record_model=BasinRecord,
        document_model=BasinDocument,
    )
)
