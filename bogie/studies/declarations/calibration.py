"""Calibration: unknown parameters fitted, within bounds, to published or measured bifurcation
values (bounded least squares, ``bogie.studies.calibrate``)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from bogie.dynamics.executors import Executor
from bogie.errors import InputError
from bogie.studies.calibrate import (
    FORMAT,
    QUANTITIES,
    Calibration,
    Request,
    Target,
    Unknown,
    calibration_document,
    evaluations_csv_rows,
    is_evaluation,
    light_evaluation,
)
from bogie.studies.motion_targets import ATTRACTOR, LYAPUNOV, MOTION_QUANTITIES, speed_path
from bogie.studies.options import Flags, Integration, Speed, Strict, StudyOptions, core_rule
from bogie.studies.registry import (
    CYCLE_POINT_CPU,
    HOPF_CPU,
    Cost,
    ListedRecords,
    Record,
    Study,
    integration_cpu_seconds,
    lyapunov_cpu_seconds,
    register,
)

Quantity = Literal[tuple(QUANTITIES)]  # type: ignore[valid-type]


def parse_unknown(text: str) -> dict[str, Any]:
    """``name=low:high[:scale]`` as a calibration unknown (the request's form)."""
    name, _, bounds = text.partition("=")
    parts = bounds.split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        entry: dict[str, Any] = {
            "name": name.strip(),
            "low": float(parts[0]),
            "high": float(parts[1]),
        }
    except ValueError:
        raise InputError(
            f"an unknown is name=low:high[:log|linear], e.g. kpy=1e6:1e7; got {text!r}"
        ) from None
    if len(parts) == 3:
        entry["scale"] = parts[2].strip()
    return entry


def parse_target(text: str) -> dict[str, Any]:
    """``quantity[@speed]=value[:weight]`` as a calibration target (the request's form)."""
    quantity, _, rest = text.partition("=")
    quantity, _, speed = quantity.strip().partition("@")
    value, _, weight = rest.partition(":")
    entry: dict[str, Any] = {"quantity": quantity}
    try:
        named = QUANTITIES.get(quantity) is not None and QUANTITIES[quantity].unit == "-"
        entry["value"] = value.strip() if named else float(value)
        if weight:
            entry["weight"] = float(weight)
        if speed:
            entry["speed"] = float(speed)
    except ValueError:
        raise InputError(
            "a target is quantity[@speed]=value[:weight], e.g. fold_speed=74.8, "
            f"base_frequency@125=3.896:100 or hopf_type=subcritical; got {text!r}"
        ) from None
    return entry


class UnknownSpec(Strict):
    """A parameter to fit, within bounds (units of docs/model.md); ``scale``: log, linear or auto
    (log where the bounds span a decade). Checked by the core (bogie.studies.calibrate)."""

    name: str
    low: float
    high: float
    scale: Literal["auto", "log", "linear"] = "auto"

    @model_validator(mode="after")
    def _core_rules(self) -> UnknownSpec:
        core_rule(Unknown, **self.model_dump())
        return self


class TargetSpec(Strict):
    """A bifurcation value or a property of the motion to reproduce
    (bogie.studies.calibrate.QUANTITIES; hopf_type, branch_point_kind and attractor take a
    name), its weight; for base_frequency, attractor and lyapunov the speed where it is
    measured, for hysteresis_end the speed its down path starts at [m/s]; for the motion
    quantities how they are computed (protocol: bogie.studies.motion_targets)."""

    quantity: Quantity  # type: ignore[valid-type]
    value: float | str
    weight: float = Field(1.0, gt=0, le=1e9)
    speed: Speed | None = None
    protocol: dict[str, Any] | None = Field(
        None,
        description="attractor: start (the path's first speed [m/s]), dv, transient, record, "
        "disturbance; hysteresis_end: dv, width, transient, record, disturbance; lyapunov: "
        "exponent, starts (two or more initial states), transient, duration, interval",
    )

    @model_validator(mode="after")
    def _core_rules(self) -> TargetSpec:
        core_rule(Target, **self.model_dump(exclude_none=True))
        return self


class SearchSpec(Strict):
    """A global stage (bogie.studies.calibrate.Search): differential evolution over the
    scaled unknowns, the least squares then from its best candidate."""

    population: int = Field(40, ge=5, le=10_000, description="candidates a generation")
    generations: int = Field(10, ge=0, le=1_000, description="generations after the first")
    seed: int = Field(0, ge=0, le=2**32 - 1, description="the random seed (a rerun: the same)")
    stage: float | None = Field(
        None,
        gt=0,
        description="compute the motion targets only where the other targets cost at most this",
    )


class CalibrationOptions(StudyOptions):
    """Fit unknown parameters, within bounds, so that the model reproduces given bifurcation
    values in the weighted least-squares sense (scipy's trust-region reflective method; the
    Jacobian's columns in parallel on the workers)."""

    unknowns: Annotated[
        list[UnknownSpec],
        Flags(
            aliases=("--unknown",),
            parse=parse_unknown,
            repeat=True,
            metavar="NAME=LOW:HIGH[:SCALE]",
        ),
    ] = Field(
        min_length=1,
        max_length=40,
        description="parameters to fit, their bounds and scale "
        "(log, linear; default: log where the bounds span a decade); repeat for several",
        json_schema_extra={"example": [{"name": "kpy", "low": 1e6, "high": 1e7}]},
    )
    targets: Annotated[
        list[TargetSpec],
        Flags(
            aliases=("--target",),
            parse=parse_target,
            repeat=True,
            metavar="QUANTITY[@SPEED]=VALUE[:WEIGHT]",
        ),
    ] = Field(
        min_length=1,
        max_length=40,
        description="values to reproduce: e.g. "
        "fold_speed=74.811:200, base_frequency@125=3.896, hopf_type=subcritical; repeat",
        json_schema_extra={"example": [{"quantity": "hopf_speed", "value": 82.6}]},
    )
    prior: float = Field(0.0, ge=0, le=1e6, description="weight of the pull toward the base")
    v_min: Speed = Field(40.0, description="lowest speed [m/s]")
    v_max: Speed = Field(140.0, description="highest speed [m/s]")
    max_evaluations: int = Field(200, ge=2, le=10_000, description="the optimiser's budget")
    tolerance: float = Field(1e-10, gt=0, lt=1, description="the optimiser's ftol, xtol, gtol")
    search: SearchSpec | None = Field(
        None,
        description="a global stage before the least squares: differential evolution "
        "(population, generations, seed; stage: the other targets' cost above which a "
        "candidate's motion targets are not computed)",
    )

    @model_validator(mode="after")
    def _core_rules(self) -> CalibrationOptions:
        core_rule(Request.from_dict, self.model_dump(mode="json"))
        return self

    def request(self) -> Request:
        return Request.from_dict(self.model_dump(mode="json"))


CalibrationOptions.__doc__ = (
    (CalibrationOptions.__doc__ or "")
    + " Quantities: "
    + "; ".join(f"{n} [{q.unit}]: {q.meaning}" for n, q in QUANTITIES.items())
)


def run(
    options: CalibrationOptions, executor: Executor, done: Sequence[Record]
) -> Iterator[Record]:
    """The optimiser here, its evaluations on the executor (the Jacobian's columns in
    parallel). Deterministic: the stored evaluations are taken, not made again, and come
    first in the stream (they are skipped here)."""
    stream = options.request().run(executor, resume=done)
    for item in itertools.islice(stream, len(done), None):
        yield item.as_dict()


def document(options: CalibrationOptions, records: Sequence[Record]) -> Record:
    return calibration_document(options.request().as_dict(), records)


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
    request = options.request()
    evaluations = options.max_evaluations + 2 * len(options.unknowns) + 1
    evaluations += request.search.evaluations if request.search is not None else 0
    targets = request.targets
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
        format=FORMAT,
        from_document=from_document,
        listed=ListedRecords("evaluations", holds=is_evaluation, light=light_evaluation),
    )
)
