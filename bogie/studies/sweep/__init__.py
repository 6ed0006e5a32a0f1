"""Speed sweeps of the bogie: the resultant bifurcation diagram (docs/model.md section 8).

``sweep`` yields one :class:`~bogie.dynamics.sweep.SweepRecord` per speed as soon as it is
computed; ``SweepResult`` collects them, finds the transitions, and writes the versioned JSON
format (the one the service streams), CSV of the section points, and the interactive diagram.

JSON format ``bogie.sweep`` version 1: the records and the document as
:mod:`bogie.studies.sweep.format` declares them (the service's OpenAPI schema serves those
models).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterator
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Annotated, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field, ValidationInfo, field_validator

from bogie.dynamics.classify import Classification, ClassifyOptions, Transition, find_transitions
from bogie.dynamics.executors import Executor, ProcessExecutor
from bogie.dynamics.integration import StepStatistics
from bogie.dynamics.sweep import (
    Direction,
    SweepRecord,
    SweepSpec,
    carried_state,
    refine_transitions,
    refinement_width,
    sweep_values,
)
from bogie.errors import InputError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE, STATE_INDEX
from bogie.studies.options import (
    Components,
    Disturbance,
    Flags,
    Integration,
    Seconds,
    Speed,
    core_rule,
    form,
    initial_state,
    parse_assignments,
)
from bogie.studies.simulate import SECTIONS

FORMAT_VERSION = 1
DEFAULT_KEEP = ("yt", "yw1")
MAX_SPEEDS = 100_000


class SpeedRange(Integration):
    """A range of speeds from v_start to v_end in steps of dv (a base of the options of the
    studies that run over one)."""

    v_start: Annotated[Speed, Flags(aliases=("--from",))] = Field(
        description="first speed [m/s]", json_schema_extra=form("from [m/s]", 1, example=60.0)
    )
    v_end: Annotated[Speed, Flags(aliases=("--to",))] = Field(
        description="last speed [m/s]", json_schema_extra=form("to [m/s]", 1, example=130.0)
    )
    dv: Annotated[float, Flags(aliases=("--step",))] = Field(
        description="speed step [m/s], with the sign of v_end - v_start",
        json_schema_extra=form("step [m/s]", 1, example=0.5),
    )

    @field_validator("dv")
    @classmethod
    def _step(cls, dv: float, info: ValidationInfo) -> float:
        start, end = info.data.get("v_start"), info.data.get("v_end")
        if start is not None and end is not None:
            core_rule(speed_grid, start, end, dv)  # (the grid's rules: dv's sign, the count)
        return dv

    def grid(self) -> list[float]:
        """The speeds of the path (a copy: built once per request, which its cost and its run
        share)."""
        return list(self.speeds)

    @cached_property
    def speeds(self) -> tuple[float, ...]:
        return tuple(speed_grid(self.v_start, self.v_end, self.dv).tolist())


class SweepOptions(SpeedRange):
    """Follow the attractor over a speed range, collect its Sigma1/Sigma2 points and classify
    the motion at each speed: the resultant bifurcation diagram."""

    direction: Direction = Field(
        "up",
        description="sweep direction",
        json_schema_extra=form(
            "direction",
            2,
            choices={"both": "up and down", "up": "up", "down": "down"},
            example="both",
        ),
    )
    transient: Seconds = Field(
        3.0, description="discarded time per speed [s]", json_schema_extra=form("transient [s]", 2)
    )
    record: float = Field(
        5.0,
        gt=0,
        le=1e5,
        description="recorded time per speed [s]",
        json_schema_extra=form("recorded [s]", 2),
    )
    warm_start: Annotated[bool, Flags(negative="--cold")] = Field(
        True, description="start each speed from the state the previous one left"
    )
    keep: Components = Field(
        list(DEFAULT_KEEP),
        min_length=1,
        max_length=14,
        description="state components kept at each crossing",
    )
    disturbance: Disturbance = Field(
        {"yw1": 1e-3},
        description="the initial state of the first speed, the rest zero [m, rad, m/s, rad/s]: "
        "a disturbance large enough reaches hunting below the linear critical speed",
        json_schema_extra=form("start from", 3),
    )
    warmup: int = Field(3, ge=0, le=50, description="speeds a parallel chunk runs before its range")
    classify: Annotated[
        dict[str, float], Flags(parse=parse_assignments, metavar="NAME=VALUE,...")
    ] = Field(
        default={},
        description="classification thresholds: "
        + ", ".join(f"{f.name} (default {f.default})" for f in fields(ClassifyOptions)),
    )
    refine: float | None = Field(
        None,
        description="then locate every change of the classification to this width [m/s] by "
        "bisection (its records come after the grid's, marked refined)",
        json_schema_extra=form("refine [m/s]", 3),
    )

    @field_validator("refine")
    @classmethod
    def _refine(cls, width: float | None, info: ValidationInfo) -> float | None:
        start, end = info.data.get("v_start"), info.data.get("v_end")
        if width is not None and start is not None and end is not None:
            core_rule(refinement_width, [start, end], width)
        return width

    @field_validator("classify")
    @classmethod
    def _classify(cls, values: dict[str, float]) -> dict[str, float]:
        core_rule(ClassifyOptions.from_values, values)
        return values


def speed_grid(v_start: float, v_end: float, dv: float) -> NDArray[np.float64]:
    """``v_start, v_start + dv, ...`` up to ``v_end`` (included when it lies on the grid)."""
    for name, value in (("v_start", v_start), ("v_end", v_end), ("dv", dv)):
        if not math.isfinite(value):
            raise InputError(f"{name} must be finite; got {name}={value!r}")
    if v_start <= 0 or v_end <= 0:
        raise InputError(f"speeds must be > 0 m/s; got v_start={v_start}, v_end={v_end}")
    if dv == 0:
        raise InputError("dv must be non-zero")
    if v_end != v_start and (v_end - v_start) * dv < 0:
        raise InputError(f"dv must have the sign of v_end - v_start = {v_end - v_start:g}")
    steps = (v_end - v_start) / dv * (1 + 1e-12) + 1e-9
    if not steps < MAX_SPEEDS:  # (also an infinite count: a step below the float resolution)
        raise InputError(
            f"the sweep has more than {MAX_SPEEDS} speeds; at most {MAX_SPEEDS} "
            f"allowed (v_start={v_start}, v_end={v_end}, dv={dv})"
        )
    count = math.floor(steps) + 1
    if count > MAX_SPEEDS:
        raise InputError(f"the sweep has {count} speeds; at most {MAX_SPEEDS} allowed")
    return np.asarray(v_start + dv * np.arange(count), dtype=np.float64)


def bogie_sweep_spec(
    params: BogieParams, options: SweepOptions, y0: ArrayLike | None = None
) -> SweepSpec:
    """The generic sweep description of ``options`` for the bogie (speed is parameter 0),
    starting from ``y0`` (14,), a full state (None: the options' disturbance)."""
    if not isinstance(params, BogieParams):
        raise InputError(f"params must be BogieParams; got {type(params).__name__}")
    start = np.array(initial_state(options.disturbance) if y0 is None else y0, dtype=float)
    if start.shape != (BOGIE.dimension,) or not np.all(np.isfinite(start)):
        raise InputError(f"y0 must be a finite state of shape ({BOGIE.dimension},)")
    return SweepSpec(
        system=BOGIE,
        base_vector=params.to_vector(1.0),
        parameter_index=0,
        disturbance=start,
        transient=options.transient,
        record=options.record,
        section=SECTIONS,
        keep=tuple(STATE_INDEX[name] for name in options.keep),
        warm_start=options.warm_start,
        integrator=options.integrator(),
        classify=ClassifyOptions.from_values(options.classify),
    )


def sweep(
    params: BogieParams,
    options: SweepOptions,
    y0: ArrayLike | None = None,
    *,
    workers: int = 1,
    executor: Executor | None = None,
) -> Iterator[SweepRecord]:
    """Sweep the speeds of ``options`` (``v_start, v_start + dv, ... v_end`` [m/s]) and yield
    one record per speed as soon as it is computed (in speed order within each direction).

    ``options.direction``: "up" (increasing speed), "down", or "both" (the two run in
    parallel, each starting from ``y0``, a full state, or else the options' disturbance).
    Each speed integrates ``transient`` seconds (discarded), then ``record`` seconds whose
    Sigma1/Sigma2 crossings are kept (components ``keep``) and classified. ``warm_start``: the
    end state at one speed starts the next; otherwise every speed starts from the
    disturbance. ``workers > 1`` (or an ``executor``) splits each direction into contiguous
    chunks run in parallel, each started ``warmup`` speeds early. ``refine`` [m/s]: then
    every change of the classification along each direction is located to that width by
    bisection (records with ``refined`` set, after the grid's; see
    :func:`bogie.dynamics.sweep.refine_transitions`). Closing the generator stops the work.
    """
    spec = bogie_sweep_spec(params, options, y0)
    if workers < 1:
        raise InputError(f"workers must be >= 1; got {workers}")
    owned = ProcessExecutor(workers) if executor is None and workers > 1 else None
    pool = executor or owned
    try:
        found: list[SweepRecord] = []
        grid = options.grid()
        for item in sweep_values(
            spec, grid, options.direction, executor=pool, warmup=options.warmup
        ):
            found.append(item)
            yield item
        if options.refine is not None:
            yield from refine_transitions(spec, found, options.refine, executor=pool)
    finally:
        if owned is not None:
            owned.close()


def record_to_dict(record: SweepRecord, components: tuple[str, ...]) -> dict[str, Any]:
    """One record in the ``bogie.sweep`` JSON format (see the module docstring)."""

    def columns(points: NDArray[np.float64]) -> dict[str, list[float]]:
        return {name: points[:, k].tolist() for k, name in enumerate(components)}

    return {
        "speed": record.value,
        "direction": record.direction,
        "index": record.index,
        "refined": record.refined,
        "sigma1": columns(record.section1),
        "sigma2": columns(record.section2),
        "amplitude": {
            name: (None if math.isnan(v) else float(v))
            for name, v in zip(components, record.amplitudes, strict=True)
        },
        "classification": record.classification.as_dict(),
        "period": record.period,
        "stats": record.stats.as_dict(),
        "status": record.status,
        "message": record.message,
        "final_state": record.final_state.tolist(),
        "carried_state": carried_state(record).tolist(),
        "chunk": record.chunk,
        "recomputed": record.recomputed,
    }


def light_record(data: dict[str, Any]) -> dict[str, Any]:
    """A stored record without its section points and states: what a document's transitions
    and chunks read of it (a long sweep's document is written from these and its records
    one by one, never all held)."""
    return {
        **data,
        "sigma1": {name: [] for name in data["sigma1"]},
        "sigma2": {name: [] for name in data["sigma2"]},
        "final_state": [],
        "carried_state": [],
    }


def record_from_dict(data: dict[str, Any], components: tuple[str, ...]) -> SweepRecord:
    """The inverse of :func:`record_to_dict`."""

    def points(section: dict[str, list[float]]) -> NDArray[np.float64]:
        columns = [np.asarray(section[name], dtype=np.float64) for name in components]
        return np.stack(columns, axis=1) if columns else np.zeros((0, 0))

    amplitude = data["amplitude"]
    return SweepRecord(
        value=float(data["speed"]),
        direction=data["direction"],
        index=int(data["index"]),
        section1=points(data["sigma1"]),
        section2=points(data["sigma2"]),
        amplitudes=np.array([np.nan if amplitude[n] is None else amplitude[n] for n in components]),
        classification=Classification.from_dict(data["classification"]),
        stats=StepStatistics(**data["stats"]),
        status=data["status"],
        message=data["message"],
        final_state=np.asarray(data["final_state"], dtype=np.float64),
        carried_state=np.asarray(data.get("carried_state", data["final_state"]), dtype=np.float64),
        refined=bool(data.get("refined", False)),
        chunk=int(data.get("chunk", 0)),
        recomputed=bool(data.get("recomputed", False)),
        period=data.get("period"),
    )


@dataclass
class SweepResult:
    """The records of a sweep, by direction, with their transitions and outputs."""

    params: BogieParams
    components: tuple[str, ...] = DEFAULT_KEEP
    settings: dict[str, Any] = field(default_factory=dict)
    records: list[SweepRecord] = field(default_factory=list)

    def add(self, record: SweepRecord) -> None:
        self.records.append(record)

    def direction(self, name: str) -> list[SweepRecord]:
        """The records of one direction in path order (refined ones between the grid speeds
        they lie between)."""
        sign = 1.0 if name == "up" else -1.0
        return sorted(
            (r for r in self.records if r.direction == name),
            key=lambda r: (r.index, sign * r.value),
        )

    def transitions(self) -> dict[str, list[Transition]]:
        found = {}
        for name in ("up", "down"):
            records = self.direction(name)
            if records:
                found[name] = find_transitions(
                    [r.value for r in records], [r.classification for r in records]
                )
        return found

    def to_dict(self) -> dict[str, Any]:
        transitions = [
            {"direction": name, **t.as_dict()}
            for name, found in self.transitions().items()
            for t in found
        ]
        return {
            "format": "bogie.sweep",
            "version": FORMAT_VERSION,
            "params": self.params.model_dump(),
            "settings": self.settings,
            "components": list(self.components),
            "records": [record_to_dict(r, self.components) for r in self.records],
            "transitions": transitions,
            "chunks": self.chunks(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SweepResult:
        """A result read back from the ``bogie.sweep`` JSON format."""
        if data.get("format") != "bogie.sweep" or data.get("version") != FORMAT_VERSION:
            raise InputError(
                f"not a bogie.sweep version {FORMAT_VERSION} document: format "
                f"{data.get('format')!r}, version {data.get('version')!r}"
            )
        components = tuple(data["components"])
        return cls(
            params=BogieParams(**data["params"]),
            components=components,
            settings=dict(data.get("settings", {})),
            records=[record_from_dict(r, components) for r in data["records"]],
        )

    def to_csv(self) -> str:
        """One row per section point: direction, speed, section (1, 2), kept components."""
        out = io.StringIO()
        writer = csv.writer(out)
        writer.writerow(
            ["direction", "speed", "section", *self.components, "classification", "refined"]
        )
        for name in ("up", "down"):
            for record in self.direction(name):
                for section, points in ((1, record.section1), (2, record.section2)):
                    for row in points:
                        writer.writerow(
                            [
                                record.direction,
                                f"{record.value:.10g}",
                                section,
                                *(f"{v:.12g}" for v in row),
                                record.classification.label,
                                record.refined,
                            ]
                        )
        return out.getvalue()

    def chunks(self) -> list[dict[str, Any]]:
        """Where the parallel chunks of each direction began, how many grid speeds each
        gave and how many of those were recomputed on the true path (see
        :func:`bogie.dynamics.sweep.sweep_values`): one entry per run of consecutive records
        of one chunk (a resumed sweep's chunks count again from 0)."""
        runs: list[dict[str, Any]] = []
        for name in ("up", "down"):
            previous = None
            for record in (r for r in self.direction(name) if not r.refined):
                if record.chunk != previous:
                    runs.append(
                        {
                            "direction": name,
                            "chunk": record.chunk,
                            "first_index": record.index,
                            "first_speed": record.value,
                            "speeds": 0,
                            "recomputed": 0,
                        }
                    )
                    previous = record.chunk
                runs[-1]["speeds"] += 1
                runs[-1]["recomputed"] += int(record.recomputed)
        return runs

    def ranges(self, name: str) -> list[tuple[float, float, str]]:
        """Contiguous speed ranges of one direction with the same classification label."""
        spans: list[tuple[float, float, str]] = []
        for record in self.direction(name):
            label = record.classification.label
            if spans and spans[-1][2] == label:
                spans[-1] = (spans[-1][0], record.value, label)
            else:
                spans.append((record.value, record.value, label))
        return spans
