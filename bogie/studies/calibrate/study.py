"""Calibration: unknown parameters fitted, within bounds, to published or measured bifurcation
values (bounded least squares, ``bogie.studies.calibrate``)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from typing import Any

from bogie.dynamics.executors import Executor
from bogie.studies.calibrate import (
    QUANTITIES,
    Calibration,
    CalibrationOptions,
    Target,
    calibrate,
    calibration_document,
    evaluations_csv_rows,
    is_evaluation,
    light_evaluation,
    request_record,
)
from bogie.studies.calibrate.format import CalibrationDocument, CalibrationStreamRecord
from bogie.studies.cost import (
    CYCLE_POINT_CPU,
    HOPF_CPU,
    integration_cpu_seconds,
    lyapunov_cpu_seconds,
)
from bogie.studies.motion_targets import ATTRACTOR, LYAPUNOV, MOTION_QUANTITIES, speed_path
from bogie.studies.options import Integration
from bogie.studies.registry import Cost, ListedRecords, Record, Study, register


def run(
    options: CalibrationOptions, executor: Executor, done: Sequence[Record]
) -> Iterator[Record]:
    """The optimiser here, its evaluations on the executor (the Jacobian's columns in
    parallel). Deterministic: the stored evaluations are taken, not made again, and come
    first in the stream (they are skipped here)."""
    stream = calibrate(options, executor=executor, resume=done)
    for item in itertools.islice(stream, len(done), None):
        yield item.as_dict()


def document(options: CalibrationOptions, records: Sequence[Record]) -> Record:
    return calibration_document(request_record(options), records)


def csv(options: CalibrationOptions, records: Sequence[Record]) -> str:
    import csv as csv_module
    import io

    out = io.StringIO()
    csv_module.writer(out).writerows(evaluations_csv_rows(records))
    return out.getvalue()


def cost(options: CalibrationOptions, workers: int = 1) -> Cost:
    # The optimiser's evaluations, the central differences at the answer, the result; each
    # the Hopf point and as much of the first branch as its targets need, and the motion
    # its motion targets simulate.
    evaluations = options.max_evaluations + 2 * len(options.unknowns) + 1
    evaluations += options.search.evaluations if options.search is not None else 0
    targets = [t.build() for t in options.targets]
    static = [t for t in targets if t.quantity not in MOTION_QUANTITIES]
    points = max((QUANTITIES[t.quantity].branch_points for t in static), default=0)
    one = (HOPF_CPU + points * CYCLE_POINT_CPU) if static else 0.0
    one += sum(motion_cpu_seconds(t) for t in targets if t.quantity in MOTION_QUANTITIES)
    return Cost(
        progress=evaluations, cpu_seconds=evaluations * one, seconds_field="max_evaluations"
    )


def motion_cpu_seconds(target: Target) -> float:
    """One evaluation's CPU seconds for a motion target, alone (targets sharing a path are
    each counted; irregular motion, whose recording is extended, costs more)."""
    protocol, speed = target.motion, float(target.speed or 0.0)
    per_speed = protocol.transient + protocol.record
    if target.quantity == LYAPUNOV:
        one = integration_cpu_seconds(speed, protocol.transient) + lyapunov_cpu_seconds(
            speed,
            Integration(),
            protocol.exponent,
            protocol.duration,
            protocol.interval,
            check=False,
        )
        return len(protocol.starts) * one
    if target.quantity == ATTRACTOR:
        assert protocol.start is not None
        path = speed_path(protocol.start, [speed], protocol.dv)
    else:  # the down path to the asked end, then the bisection
        path = speed_path(speed, [min(float(target.value), speed)], protocol.dv)
        path += [path[-1]] * math.ceil(math.log2(protocol.dv / protocol.width))
    return sum(integration_cpu_seconds(v, per_speed) for v in path)


def note(record: Record) -> str | None:
    if record.get("type") != "evaluation":
        return None
    worst = max((abs(r) for r in (record["residuals"] or {}).values()), default=0.0)
    state = f"failed: {record['failure']}" if record["failure"] else f"largest residual {worst:.3g}"
    return f"{record['index']:4d} {record['purpose']:11s} cost {record['cost']:.6g}, {state}"


def _cell(value: Any) -> str:
    return f"{value:.8g}" if isinstance(value, float) else str(value)


def summary(document: Record) -> str:
    """The result as the tables a reader wants: targets, unknowns, what is not identified."""
    if not document["finished"]:
        return "not finished"
    verdict = "converged" if document["converged"] else "not converged"
    lines = [
        f"{verdict} after {len(document['evaluations'])} evaluations: "
        f"{document['message']}; cost {document['cost']:.6g}",
        "",
        f"  {'target':26s} {'computed':>14s} {'target':>14s} {'rel. error':>11s}",
    ]
    for t in document["targets"]:
        if t["relative_error"] is None:  # a constraint, a class, an exponent: no relative error
            if "met" in t:
                shown = "met" if t["met"] else "NOT met"
            else:  # (an exponent: its residual, in units of its spread)
                shown = f"res. {t['residual']:+.3g}"
            lines.append(
                f"  {t['key']:26s} {_cell(t['computed']):>14s} {_cell(t['value']):>14s} "
                f"{shown:>11s}"
            )
        else:
            lines.append(
                f"  {t['key'] + ' [' + t['unit'] + ']':26s} {t['computed']:14.8g} "
                f"{t['value']:14.8g} {t['relative_error']:11.2e}"
            )
    lines += ["", f"  {'unknown':8s} {'fitted':>14s} {'start':>14s} {'bounds':>24s}"]
    for u in document["unknowns"]:
        bound = f"  ON THE {u['at_bound'].upper()} BOUND" if u["at_bound"] else ""
        lines.append(
            f"  {u['name']:8s} {u['fitted']:14.8g} {u['start']:14.8g} "
            f"{'[' + format(u['low'], 'g') + ', ' + format(u['high'], 'g') + ']':>24s}"
            f" {u['scale']}{bound}"
        )
    values = ", ".join(f"{v:.3g}" for v in document["singular_values"])
    lines += ["", f"  singular values of the weighted sensitivities: {values}"]
    for free in document["unidentified"]:
        combination = " ".join(f"{c:+.3f} d ln {n}" for n, c in free["combination"].items())
        lines.append(
            f"  not identified by the targets: {combination} "
            f"(singular value {free['singular_value']:.2g})"
        )
    return "\n".join(lines)


def failed(document: Record) -> bool:
    return not (document["finished"] and document["converged"])


def from_document(document: Record) -> Calibration | None:
    """The :class:`Calibration` of the document; None before the fit has ended (its
    evaluations so far are the document's)."""
    return Calibration.from_dict(document) if document.get("finished") else None


STUDY = register(
    Study(
        name="calibration",
        command="calibrate",
        rank=70,
        title="fit unknown parameters to bifurcation values (published or measured)",
        description=CalibrationOptions.__doc__ or "",
        options=CalibrationOptions,
        custom_run=run,
        document=document,
        csv=csv,
        cost=cost,
        summary=summary,
        note=note,
        failed=failed,
        unit="evaluations",
        record_model=CalibrationStreamRecord,
        document_model=CalibrationDocument,
        from_document=from_document,
        listed=ListedRecords("evaluations", holds=is_evaluation, light=light_evaluation),
    )
)
