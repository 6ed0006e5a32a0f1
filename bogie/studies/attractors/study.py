"""Attractors: the attractor map over a speed range, with basin fractions from random starts."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

from bogie.dynamics.executors import Executor
from bogie.studies.attractors import AttractorOptions, attractor_map
from bogie.studies.attractors.format import AttractorsDocument, SpeedAttractorsRecord
from bogie.studies.cost import cpu_seconds_per_second
from bogie.studies.registry import Cost, Record, Study, register

# [s] simulated until a start of the bogie is told, on average: 5.9 s from the default box over
# the attractor map of gao2012 from 60 to 160 m/s (3 to 8 s a speed), measured on 24 December
# 2026.
SETTLE_SECONDS = 6.0


def run(options: AttractorOptions, executor: Executor, done: Sequence[Record]) -> Iterator[Record]:
    return attractor_map(options.params.build(), options, executor, done)


def document(options: AttractorOptions, records: Sequence[Record]) -> Record:
    speeds = [dict(r) for r in records if r["type"] == "speed_attractors"]
    tracks: dict[str, Record] = {}
    for record in speeds:
        for entry in record["attractors"]:
            track = tracks.setdefault(
                entry["name"],
                {"name": entry["name"], "label": entry["label"], "speeds": [], "fractions": []},
            )
            track["speeds"].append(record["speed"])
            track["fractions"].append(entry["fraction"])
    return {
        "format": "bogie.attractors",
        "version": 1,
        "params": options.params.build().model_dump(),
        "settings": options.model_dump(mode="json"),
        "speeds": speeds,
        "tracks": list(tracks.values()),
    }


def csv(options: AttractorOptions, records: Sequence[Record]) -> str:
    amplitudes = [f"amplitude_{name}" for name in options.keep]
    lines = [",".join(["speed", "attractor", "label", "fraction", "standard_error", *amplitudes])]
    for record in (r for r in records if r["type"] == "speed_attractors"):
        for entry in record["attractors"]:
            cells = [f"{entry['amplitude'][name]:.10g}" for name in options.keep]
            lines.append(
                f'{record["speed"]:.10g},{entry["name"]},"{entry["label"]}",'
                f"{entry['fraction']:.10g},{entry['standard_error']:.10g}," + ",".join(cells)
            )
        share = record["unresolved"] / record["starts"]
        lines.append(
            f"{record['speed']:.10g},unresolved,unresolved,{share:.10g},,"
            + "," * (len(amplitudes) - 1)
        )
    return "\r\n".join(lines) + "\r\n"


def cost(options: AttractorOptions, workers: int = 1) -> Cost:
    speeds = options.grid()
    per_start = min(SETTLE_SECONDS, options.budget)
    simulated = len(speeds) * options.starts * per_start
    cpu = sum(options.starts * per_start * cpu_seconds_per_second(v, options) for v in speeds)
    return Cost(
        progress=len(speeds),
        simulated_seconds=simulated,
        seconds_field="budget",
        grids={"v_start": ("speeds", len(speeds))},
        cpu_seconds=cpu,
    )


def note(record: Record) -> str | None:
    found = ", ".join(
        f"{a['name']} {a['label']} {100 * a['fraction']:.0f}%" for a in record["attractors"]
    )
    unresolved = f"; {record['unresolved']} unresolved" if record["unresolved"] else ""
    return f"{record['speed']:.4g} m/s: {found}{unresolved}"


def summary(document: Record) -> str:
    lines = [f"{len(document['speeds'])} speeds, {len(document['tracks'])} attractors"]
    for track in document["tracks"]:
        low, high = min(track["speeds"]), max(track["speeds"])
        lines.append(
            f"  {track['name']} ({track['label']}): {low:.6g} to {high:.6g} m/s, "
            f"basin up to {100 * max(track['fractions']):.0f}%"
        )
    return "\n".join(lines)


def figure(document: Record) -> Any:
    """View 14 of docs/figures.md: the attractors' resultant diagram (each one's points on Σ1
    and R(Σ2), a pair by its first member) and under it their basin fractions against the
    speed."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    from bogie.studies.figure_style import (
        ATTRACTOR_COLOURS,
        ATTRACTOR_SYMBOLS,
        AXIS_NUMBERS,
        COLOURS,
        OTHER_BRANCH_COLOUR,
    )

    keep = document["settings"]["keep"]
    column = keep.index("yw1") if "yw1" in keep else 0
    shown = keep[column]
    factor, unit = (1e3, "mm") if shown == "yw1" else (1.0, "SI")
    names = [track["name"] for track in document["tracks"]]
    symbols = {n: ATTRACTOR_SYMBOLS[k % len(ATTRACTOR_SYMBOLS)] for k, n in enumerate(names)}
    made = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08)
    for key, colour, label in (
        ("section1", COLOURS["up-1"], "Σ1"),
        ("section2", COLOURS["up-2"], "R(Σ2)"),
    ):
        points = [
            (record["speed"], point[column] * factor, entry)
            for record in document["speeds"]
            for entry in record["attractors"]
            for point in entry[key]
        ]
        made.add_trace(
            go.Scatter(
                x=[speed for speed, _, _ in points],
                y=[value for _, value, _ in points],
                text=[f"{e['name']}: {e['label']}" for _, _, e in points],
                mode="markers",
                marker={"color": colour, "symbol": [symbols[e["name"]] for _, _, e in points]},
                name=label,
            ),
            row=1,
            col=1,
        )
    for k, track in enumerate(document["tracks"]):
        colour = ATTRACTOR_COLOURS[k % len(ATTRACTOR_COLOURS)]
        entries = [
            (record["speed"], entry)
            for record in document["speeds"]
            for entry in record["attractors"]
            if entry["name"] == track["name"]
        ]
        made.add_trace(
            go.Scatter(
                x=[speed for speed, _ in entries],
                y=[entry["fraction"] for _, entry in entries],
                error_y={
                    "type": "data",
                    "array": [e["standard_error"] for _, e in entries],
                    "color": colour,
                },
                mode="lines+markers",
                marker={"color": colour, "symbol": symbols[track["name"]]},
                line={"color": colour},
                name=f"{track['name']}: {track['label']}",
            ),
            row=2,
            col=1,
        )
    records = document["speeds"]
    made.add_trace(
        go.Scatter(
            x=[r["speed"] for r in records],
            y=[r["unresolved"] / r["starts"] for r in records],
            mode="lines",
            line={"dash": "dot", "color": OTHER_BRANCH_COLOUR},
            name="unresolved",
        ),
        row=2,
        col=1,
    )
    made.update_layout(title="Attractors and their basins against the speed")
    made.update_xaxes(title="speed V [m/s]", row=2, col=1, **AXIS_NUMBERS)
    made.update_yaxes(title=f"{shown} on Σ1 and R(Σ2) [{unit}]", row=1, col=1, **AXIS_NUMBERS)
    made.update_yaxes(title="basin fraction", row=2, col=1, **AXIS_NUMBERS)
    return made


STUDY = register(
    Study(
        name="attractors",
        rank=90,
        title="the attractors over a speed range and their basins, from random starts",
        description=AttractorOptions.__doc__ or "",
        options=AttractorOptions,
        custom_run=run,
        document=document,
        csv=csv,
        cost=cost,
        summary=summary,
        note=note,
        figure=figure,
        unit="speeds",
        record_model=SpeedAttractorsRecord,
        document_model=AttractorsDocument,
    )
)
