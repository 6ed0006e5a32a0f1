"""Map: the critical speeds (A, C, D) against a second parameter of the bogie."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

from bogie.dynamics.executors import Executor, Task
from bogie.studies.cost import HOPF_CPU
from bogie.studies.map import CURVES, MapOptions, map_changes, point_task, unit_of
from bogie.studies.map.format import MapDocument, MapPointRecord
from bogie.studies.registry import Cost, Record, Study, register

SPEEDS = {"hopf": "V_A", "fold": "V_C", "branch_point": "V_D"}
# [s] A, C and D of one bogie, as a map measures them (the branch followed from A to D): 2.0 s
# (the reference bogie with mu = 0.3, D at 87 m/s) to 7.8 s (gao2012, and the reference bogie:
# D at 125 m/s), measured on this project's 2-core machine on 24 December 2026.
SPECIAL_POINTS_CPU = 7.8


def run(options: MapOptions, executor: Executor, done: Sequence[Record]) -> Iterator[Record]:
    """The points not stored yet, computed in parallel on the executor, each yielded in the
    order of the values (so that the records are the same on any number of workers)."""
    params = options.params.build()
    stored = {r["value"] for r in done}
    todo = [v for v in options.values() if v not in stored]
    curves = tuple(options.curves)
    tasks = [
        Task(point_task, (params, options.parameter, v, curves, options.v_min, options.v_max))
        for v in todo
    ]
    finished: dict[int, Record] = {}
    released = 0
    for index, record in executor.stream(tasks):
        finished[index] = record
        while released in finished:
            yield finished.pop(released)
            released += 1


def document(options: MapOptions, records: Sequence[Record]) -> Record:
    points = sorted((dict(r) for r in records), key=lambda r: r["value"])
    return {
        "format": "bogie.map",
        "version": 1,
        "params": options.params.build().model_dump(),
        "settings": options.model_dump(mode="json"),
        "parameter": options.parameter,
        "unit": unit_of(options.parameter),
        "points": points,
        "changes": map_changes(points),
    }


def csv(options: MapOptions, records: Sequence[Record]) -> str:
    names = [q for curve in options.curves for q in CURVES[curve]]
    lines = [",".join([options.parameter, *names])]
    for r in sorted(records, key=lambda r: r["value"]):
        cells = [_cell(r[q]) for q in names]
        lines.append(",".join([f"{r['value']:.10g}", *cells]))
    return "\r\n".join(lines) + "\r\n"


def _cell(value: Any) -> str:
    return "" if value is None else f"{value:.10g}" if isinstance(value, float) else str(value)


def cost(options: MapOptions, workers: int = 1) -> Cost:
    per_point = SPECIAL_POINTS_CPU if set(options.curves) - {"hopf"} else HOPF_CPU
    return Cost(
        progress=options.count, cpu_seconds=options.count * per_point, seconds_field="count"
    )


def note(record: Record) -> str | None:
    speeds = [
        f"{SPEEDS[curve]} {record[CURVES[curve][0]]:.4f}"
        for curve in CURVES
        if record.get(CURVES[curve][0]) is not None
    ]
    kind = f" ({record['hopf_type']})" if record.get("hopf_type") else ""
    missing = "".join(f"; no {SPEEDS[c]}: {why}" for c, why in record["unreached"].items())
    return f"{record['parameter']} = {record['value']:.6g}: " + ", ".join(speeds) + kind + missing


def summary(document: Record) -> str:
    lines = [f"{len(document['points'])} values of {document['parameter']} [{document['unit']}]"]
    for change in document["changes"]:
        low, high = change["between"]
        what = {
            "generalised_hopf": f"the Hopf point turns {change['after']}: a generalised Hopf "
            "point GH",
            "appears": f"{SPEEDS[change['curve']]} appears",
            "disappears": f"{SPEEDS[change['curve']]} disappears",
        }[change["kind"]]
        lines.append(f"  between {low:.6g} and {high:.6g}: {what}")
    return "\n".join(lines)


def failed(document: Record) -> bool:
    """No value of the parameter has a Hopf point in the speeds searched."""
    return all(p.get("hopf_speed") is None for p in document["points"])


def figure(document: Record) -> Any:
    """The critical-speed map: V_A, V_C and V_D against the parameter."""
    import plotly.graph_objects as go

    from bogie.studies.figure_style import AXIS_NUMBERS

    points = document["points"]
    made = go.Figure()
    for curve, speed in SPEEDS.items():
        key = CURVES[curve][0]
        if any(key in p for p in points):
            made.add_trace(
                go.Scatter(
                    x=[p["value"] for p in points],
                    y=[p.get(key) for p in points],
                    mode="lines+markers",
                    name=speed,
                )
            )
    made.update_layout(
        title=f"Critical speeds against {document['parameter']}",
        xaxis={"title": f"{document['parameter']} [{document['unit']}]", **AXIS_NUMBERS},
        yaxis={"title": "speed V [m/s]", **AXIS_NUMBERS},
    )
    return made


STUDY = register(
    Study(
        name="map",
        rank=80,
        title="the critical speeds (A, C, D) against a second parameter",
        description=MapOptions.__doc__ or "",
        options=MapOptions,
        custom_run=run,
        document=document,
        csv=csv,
        cost=cost,
        summary=summary,
        note=note,
        failed=failed,
        figure=figure,
        unit="values",
        record_model=MapPointRecord,
        document_model=MapDocument,
    )
)
