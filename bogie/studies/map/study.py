"""Map: the critical speeds (A, C, D) against a second parameter of the bogie."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from bogie.dynamics.executors import Executor, Task
from bogie.studies.cost import HOPF_CPU
from bogie.studies.figure_style import MAP_MARKERS, crossing_words, marker_label
from bogie.studies.map import (
    CURVE_POINTS,
    CURVE_RECORDS,
    CURVE_STEP,
    CURVES,
    SPEED_NAMES,
    MapOptions,
    curve_name,
    hopf_curve,
    map_changes,
    point_task,
    told_by_the_curve,
    unit_of,
)
from bogie.studies.map.format import MapDocument, MapRecord
from bogie.studies.map.special_curves import RECORD_TYPES, special_curve_task
from bogie.studies.registry import Cost, Record, Study, register

# [s] A, C and D of one bogie, as a map measures them (the branch followed from A to D): 2.0 s
# (the reference bogie with mu = 0.3, D at 87 m/s) to 7.8 s (gao2012, and the reference bogie:
# D at 125 m/s), measured on this project's 2-core machine on 24 December 2026.
SPECIAL_POINTS_CPU = 7.8
# [s] a point of a continued curve of C or D (the branch restarted at the last one's orbit and
# followed to the point again): measured on gao2012 along k0, 24 December 2026.
CURVE_POINT_CPU = 0.5


def _ends(record: Record, curve: str, order: int = 1) -> bool:
    """Whether ``record`` ends the continued curve of ``curve`` (its ``order``-th)."""
    if curve == "hopf":
        return bool(record["type"] == "hopf_curve_end")
    return record["type"] == "special_curve_end" and _named(record, curve, order)


def _named(record: Record, curve: str, order: int) -> bool:
    return bool(record["curve"] == curve and record.get("order", 1) == order)


def _of_curve(record: Record, curve: str, order: int = 1) -> bool:
    """Whether ``record`` belongs to the continued curve of ``curve`` (its ``order``-th)."""
    if curve == "hopf":
        return record["type"] in CURVE_RECORDS
    return (
        (record["type"] == RECORD_TYPES[curve] and record.get("order", 1) == order)
        or (
            record["type"] in ("cusp", "curve_grazing", "curve_crossing", "curve_turn")
            and _named(record, curve, order)
        )
        or _ends(record, curve, order)
    )


def _curve_name(record: Record) -> str:
    return curve_name(record["curve"], record.get("order", 1))


def run(options: MapOptions, executor: Executor, done: Sequence[Record]) -> Iterator[Record]:
    """The continued curves (the Hopf curve, then those of C and D, as ``curves`` asks) and the
    grid's points, all computed at once on the executor and released in that order (a curve's
    records as they come once the ones before it are out; the points in the order of the
    values), so that the records are the same on any number of workers. A resumed map
    recomputes an unfinished curve and skips its stored records, and computes the grid's
    points not stored yet."""
    params = options.params.build()
    tasks: list[Task] = []
    ends: list[Callable[[Record], bool]] = []
    skips: list[int] = []
    followed = [
        (curve, order)
        for curve in CURVES
        if curve in options.curves
        for order in range(1, (options.strikes if curve == "grazing" else 1) + 1)
    ]
    for curve, order in followed:
        stored = [r for r in done if _of_curve(r, curve, order)]
        if any(_ends(r, curve, order) for r in stored):
            continue
        if curve == "hopf":
            tasks.append(Task(hopf_curve, (params, options)))
        else:
            tasks.append(Task(special_curve_task, (params, options, curve, order)))
        ends.append(functools.partial(_ends, curve=curve, order=order))
        skips.append(len(stored))
    stored_values = {r["value"] for r in done if r["type"] == "map_point"}
    curves = tuple(options.curves)
    for value in (v for v in options.values() if v not in stored_values):
        tasks.append(
            Task(
                point_task, (params, options.parameter, value, curves, options.v_min, options.v_max)
            )
        )
        ends.append(lambda record: True)
        skips.append(0)
    yield from in_task_order(executor.stream(tasks), ends, skips)


def in_task_order(
    stream: Iterator[tuple[int, Record]],
    ends: Sequence[Callable[[Record], bool]],
    skips: Sequence[int],
) -> Iterator[Record]:
    """The items of a stream of tasks, task after task (each task's as they come once those
    before it have ended: ``ends[k]`` tells task k's last item), the first ``skips[k]`` of
    task k left out."""
    count = len(ends)
    pending: list[list[Record]] = [[] for _ in range(count)]
    seen = [0] * count
    finished = [False] * count
    current = 0
    for index, record in stream:
        seen[index] += 1
        finished[index] = finished[index] or ends[index](record)
        if seen[index] > skips[index]:
            pending[index].append(record)
        while current < count:
            yield from pending[current]
            pending[current] = []
            if not finished[current]:
                break
            current += 1


def document(options: MapOptions, records: Sequence[Record]) -> Record:
    points = sorted((dict(r) for r in records if r["type"] == "map_point"), key=_value)
    return {
        "format": "bogie.map",
        "version": 1,
        "params": options.params.build().model_dump(),
        "settings": options.model_dump(mode="json"),
        "parameter": options.parameter,
        "unit": unit_of(options.parameter),
        "points": points,
        "changes": told_by_the_curve(
            map_changes(points), [r for r in records if r["type"] == "double_hopf"]
        ),
        "hopf_curve": [dict(r) for r in records if r["type"] == "hopf_curve"],
        "hopf_curve_end": next((dict(r) for r in records if r["type"] == "hopf_curve_end"), None),
        **{name: [dict(r) for r in records if r["type"] == name] for name in RECORD_TYPES.values()},
        # (the codimension-2 points, each kind in its list: view 13 marks them from these)
        **{
            marker["document"]: [dict(r) for r in records if r["type"] == marker["type"]]
            for marker in MAP_MARKERS
        },
        "curve_ends": [dict(r) for r in records if r["type"] == "special_curve_end"],
    }


def _value(record: Record) -> float:
    return float(record["value"])


def csv(options: MapOptions, records: Sequence[Record]) -> str:
    names = [q for curve in options.curves for q in CURVES[curve]]
    lines = [",".join([options.parameter, *names])]
    for r in sorted((r for r in records if r["type"] == "map_point"), key=_value):
        cells = [_cell(r[q]) for q in names]
        lines.append(",".join([f"{r['value']:.10g}", *cells]))
    return "\r\n".join(lines) + "\r\n"


def _cell(value: Any) -> str:
    return "" if value is None else f"{value:.10g}" if isinstance(value, float) else str(value)


def cost(options: MapOptions, workers: int = 1) -> Cost:
    per_point = SPECIAL_POINTS_CPU if set(options.curves) - {"hopf"} else HOPF_CPU
    # The Hopf curve: its type tested at each point (HOPF_CPU each: one small cycle).
    # (some 2 of the plane of the ranges long, at most: its steps at most 1/curve_points of it)
    steps = 2 * max(1 / CURVE_STEP, options.curve_points)
    curve = HOPF_CPU * min(CURVE_POINTS, steps) if "hopf" in options.curves else 0.0
    # The curves of C and D: the first point as the grid's, then a restart per value.
    curves = len(set(RECORD_TYPES) & set(options.curves))
    curves += options.strikes - 1 if "grazing" in options.curves else 0
    special = curves * (SPECIAL_POINTS_CPU + len(options.curve_values()) * CURVE_POINT_CPU)
    return Cost(
        progress=options.count,
        cpu_seconds=options.count * per_point + curve + special,
        seconds_field="count",
    )


def note(record: Record) -> str | None:
    if record["type"] == "generalised_hopf":
        return (
            f"GH (generalised Hopf) at {record['parameter']} = {record['value']:.8g} "
            f"(+-{record['precision']:.1e}), V_A = {record['hopf_speed']:.6f} m/s"
        )
    if record["type"] == "double_hopf":
        words = "double Hopf" if record["kind"] == "double_hopf" else "zero-Hopf"
        return (
            f"{words} at {record['parameter']} = {record['value']:.8g} "
            f"(+-{record['precision']:.1e}), V_A = {record['hopf_speed']:.6f} m/s: beyond it a "
            f"pair of {record['other_frequency']:.4g} Hz crosses first"
        )
    if record["type"] == "curve_grazing":
        return (
            f"{record['kind'].replace('_', '-')} point (the orbit of the curve of "
            f"{_curve_name(record)} reaches or leaves flange {record['switching_function']}) "
            f"at {record['parameter']} = {record['value']:.8g} (+-{record['precision']:.1e}), "
            f"V = {record['speed']:.6f} m/s"
        )
    if record["type"] == "curve_crossing":
        return (
            f"{crossing_words(record['kind'])} point (another multiplier of the curve of "
            f"{_curve_name(record)}'s cycle crosses the unit circle) at "
            f"{record['parameter']} = {record['value']:.8g} (+-{record['precision']:.1e}), "
            f"V = {record['speed']:.6f} m/s"
        )
    if record["type"] == "curve_turn":
        return (
            f"the curve of {_curve_name(record)} turns back at {record['parameter']} = "
            f"{record['value']:.8g} (+-{record['precision']:.1e}), V = {record['speed']:.6f} "
            "m/s: its point meets another of its kind there"
        )
    if record["type"] == "cusp":
        return (
            f"a cusp of cycles (the fold C meets a fold of the other turn) at "
            f"{record['parameter']} = {record['value']:.8g} (+-{record['precision']:.1e}), "
            f"V = {record['speed']:.6f} m/s"
        )
    if record["type"] == "hopf_curve_end":
        return f"the Hopf curve: {record['points']} points, {record['reason']}"
    if record["type"] == "special_curve_end":
        speed = _curve_name(record)
        return f"the curve of {speed}: {record['points']} points, {record['reason']}"
    if record["type"] != "map_point":
        return None
    speeds = [
        f"{SPEED_NAMES[curve]} {record[CURVES[curve][0]]:.4f}"
        for curve in CURVES
        if record.get(CURVES[curve][0]) is not None
    ]
    kind = f" ({record['hopf_type']})" if record.get("hopf_type") else ""
    missing = "".join(f"; no {SPEED_NAMES[c]}: {why}" for c, why in record["unreached"].items())
    return f"{record['parameter']} = {record['value']:.6g}: " + ", ".join(speeds) + kind + missing


def summary(document: Record) -> str:
    lines = [f"{len(document['points'])} values of {document['parameter']} [{document['unit']}]"]
    end = document["hopf_curve_end"]
    if end is not None:
        lines.append(f"the Hopf curve: {end['points']} points ({end['reason']})")
        lines += [
            f"  GH at {gh['value']:.8g} (V_A {gh['hopf_speed']:.6f} m/s)"
            for gh in document["generalised_hopf"]
        ]
        lines += [
            f"  {'double Hopf' if hh['kind'] == 'double_hopf' else 'zero-Hopf'} at "
            f"{hh['value']:.8g} (V_A {hh['hopf_speed']:.6f} m/s; the other pair "
            f"{hh['other_frequency']:.4g} Hz)"
            for hh in document.get("double_hopf", [])
        ]
    for end in document["curve_ends"]:
        lines.append(f"the curve of {_curve_name(end)}: {end['points']} points ({end['reason']})")
    lines += [
        f"  a cusp of cycles at {cusp['value']:.8g} (V {cusp['speed']:.6f} m/s)"
        for cusp in document.get("cusps", [])
    ]
    lines += [
        f"  a {g['kind'].replace('_', '-')} point at {g['value']:.8g} (V {g['speed']:.6f} m/s)"
        for g in document.get("curve_grazings", [])
    ]
    lines += [
        f"  the curve of {_curve_name(t)} turns back at {t['value']:.8g} (V {t['speed']:.6f} m/s)"
        for t in document.get("curve_turns", [])
    ]
    lines += [
        f"  a {crossing_words(c['kind'])} point at {c['value']:.8g} (V {c['speed']:.6f} m/s)"
        for c in document.get("curve_crossings", [])
    ]
    for change in document["changes"]:
        low, high = change["between"]
        what = {
            "critical_pair": f"the Hopf point turns {change['after']}: another eigenvalue "
            "crosses first (a double Hopf point on the continued curve lies between)",
            "generalised_hopf": f"the Hopf point turns {change['after']}: a generalised Hopf "
            "point GH",
            "appears": f"{SPEED_NAMES[change['curve']]} appears",
            "disappears": f"{SPEED_NAMES[change['curve']]} disappears",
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

    points, curve_points = document["points"], document["hopf_curve"]
    made = go.Figure()
    if curve_points:
        made.add_trace(
            go.Scatter(
                x=[p["value"] for p in curve_points],
                y=[p["hopf_speed"] for p in curve_points],
                mode="lines",
                name="V_A (continued)",
            )
        )
    # The codimension-2 points, each kind marked and named on the curve it lies on.
    for marker in MAP_MARKERS:
        marked = document.get(marker["document"], [])
        if marked:
            made.add_trace(
                go.Scatter(
                    x=[p["value"] for p in marked],
                    y=[p[marker["speed"]] for p in marked],
                    mode="markers+text",
                    text=[marker_label(marker, p) for p in marked],
                    textposition=marker["position"],
                    marker={"size": 9, "symbol": marker["symbol"]},
                    name=marker["name"],
                )
            )
    for curve in RECORD_TYPES:
        continued = document.get(RECORD_TYPES[curve], [])
        for order in sorted({p.get("order", 1) for p in continued}):
            line = [p for p in continued if p.get("order", 1) == order]
            made.add_trace(
                go.Scatter(
                    x=[p["value"] for p in line],
                    y=[p["speed"] for p in line],
                    mode="lines",
                    name=f"{curve_name(curve, order)} (continued)",
                )
            )
    for curve, speed in SPEED_NAMES.items():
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
        counts=lambda record: record["type"] == "map_point",  # (the grid's values)
        record_model=MapRecord,
        document_model=MapDocument,
    )
)
