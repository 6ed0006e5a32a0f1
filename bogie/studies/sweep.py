"""Speed sweeps of the bogie: the resultant bifurcation diagram (docs/model.md section 8).

``sweep`` yields one :class:`~bogie.dynamics.sweep.SweepRecord` per speed as soon as it is
computed; ``SweepResult`` collects them, finds the transitions, and writes the versioned JSON
format (the one the service streams), CSV of the section points, and the interactive diagram.

JSON format ``bogie.sweep`` version 1::

    {"format": "bogie.sweep", "version": 1,
     "params": {...}, "settings": {...}, "components": ["yt", "yw1"],
     "records": [record, ...], "transitions": [transition, ...], "chunks": [chunk, ...]}

    record = {"speed": 100.0 [m/s], "direction": "up" | "down", "index": 0,
              "refined": false,   # true: a bisection point between grid speeds (--refine)
              "sigma1": {"yt": [...], "yw1": [...]},    # crossings with yt >= 0 [m]
              "sigma2": {"yt": [...], "yw1": [...]},    # crossings with yt < 0, not mirrored
              "amplitude": {"yt": 0.0, "yw1": 0.0},     # max |value| while recording [m]
              "classification": {"kind": "stationary" | "periodic" | "irregular",
                                 "points": [n1, n2] | null, "symmetric": true | false | null,
                                 "asymmetry": 0.0 | null (incomparable),
                                 "amplitude": 0.0, "label": "..."},
              "period": 0.25 | null,  # [s] of periodic motion (n1 Sigma1 crossings' time)
              "stats": {"steps": ..., ...}, "status": "success", "message": "...",
              "final_state": [14 numbers],     # at the end of the recording
              "carried_state": [14 numbers],   # handed to the next speed (last Σ1 crossing)
              "chunk": 0,          # which parallel chunk of its direction computed it
              "recomputed": false} # on the true path after a speculative chunk's start

    chunk = {"direction": "up", "chunk": 1, "first_index": 40, "first_speed": 80.0,
             "speeds": 40, "recomputed": 1}   # per run of records of one chunk, path order

    transition = {"direction": "up", "before": 84.9, "after": 85.0, "label": "...",
                  "kind_before": "...", "kind_after": "..."}
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.classify import Classification, ClassifyOptions, Transition, find_transitions
from bogie.dynamics.executors import Executor, ProcessExecutor
from bogie.dynamics.integration import StepStatistics
from bogie.dynamics.sweep import (
    DIRECTIONS,
    SweepRecord,
    SweepSpec,
    carried_state,
    refine_transitions,
    refinement_width,
    sweep_values,
)
from bogie.errors import InputError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE, STATE_INDEX, state
from bogie.studies.simulate import SECTIONS

FORMAT_VERSION = 1
DEFAULT_KEEP = ("yt", "yw1")
MAX_SPEEDS = 100_000


def speed_grid(v_start: float, v_end: float, dv: float) -> NDArray[np.float64]:
    """``v_start, v_start + dv, ...`` up to ``v_end`` (included when it lies on the grid)."""
    for name, value in (("v_start", v_start), ("v_end", v_end), ("dv", dv)):
        if not math.isfinite(value):
            raise InputError(f"{name} must be finite; got {name}={value!r}")
    if v_start <= 0 or v_end <= 0:
        raise InputError(f"speeds must be > 0 m/s; got v_start={v_start}, v_end={v_end}")
    if dv == 0 or (v_end != v_start and (v_end - v_start) * dv < 0):
        raise InputError(
            f"dv must be non-zero with the sign of v_end - v_start; got dv={dv} for "
            f"{v_start} -> {v_end}"
        )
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
    params: BogieParams,
    *,
    transient: float = 3.0,
    record: float = 5.0,
    disturbance: ArrayLike | None = None,
    warm_start: bool = True,
    keep: Iterable[str] = DEFAULT_KEEP,
    method: str = "DOP853",
    rtol: float = 1e-8,
    atol: float = 1e-12,
    classify: ClassifyOptions | None = None,
) -> SweepSpec:
    """The generic sweep description for the bogie (speed is parameter 0)."""
    if not isinstance(params, BogieParams):
        raise InputError(f"params must be BogieParams; got {type(params).__name__}")
    names = tuple(keep)
    unknown = [name for name in names if name not in STATE_INDEX]
    if unknown or not names:
        raise InputError(f"keep must name state components; unknown: {unknown or 'none given'}")
    y0 = state(yw1=1e-3) if disturbance is None else np.array(disturbance, dtype=float)
    if y0.shape != (BOGIE.dimension,) or not np.all(np.isfinite(y0)):
        raise InputError(f"disturbance must be a finite state of shape ({BOGIE.dimension},)")
    return SweepSpec(
        system=BOGIE,
        base_vector=params.to_vector(1.0),
        parameter_index=0,
        disturbance=y0,
        transient=float(transient),
        record=float(record),
        section=SECTIONS,
        keep=tuple(STATE_INDEX[name] for name in names),
        warm_start=warm_start,
        integrator={"method": method, "rtol": rtol, "atol": atol},
        classify=classify or ClassifyOptions(),
    )


def sweep(
    params: BogieParams,
    v_start: float,
    v_end: float,
    dv: float,
    *,
    direction: str = "up",
    transient: float = 3.0,
    record: float = 5.0,
    disturbance: ArrayLike | None = None,
    warm_start: bool = True,
    keep: Iterable[str] = DEFAULT_KEEP,
    workers: int = 1,
    executor: Executor | None = None,
    warmup: int = 3,
    method: str = "DOP853",
    rtol: float = 1e-8,
    atol: float = 1e-12,
    classify: ClassifyOptions | None = None,
    refine: float | None = None,
) -> Iterator[SweepRecord]:
    """Sweep the speeds ``v_start, v_start + dv, ... v_end`` [m/s] and yield one record per
    speed as soon as it is computed (in speed order within each direction).

    ``direction``: "up" (increasing speed), "down", or "both" (the two run in parallel, each
    starting from ``disturbance``, default ``yw1 = 1 mm``). Each speed integrates ``transient``
    seconds (discarded), then ``record`` seconds whose Sigma1/Sigma2 crossings are kept
    (components ``keep``) and classified. ``warm_start``: the end state at one speed starts the
    next; otherwise every speed starts from ``disturbance``. ``workers > 1`` (or an
    ``executor``) splits each direction into contiguous chunks run in parallel, each started
    ``warmup`` speeds early. ``refine`` [m/s]: then every change of the classification along
    each direction is located to that width by bisection (records with ``refined`` set, after
    the grid's; see :func:`bogie.dynamics.sweep.refine_transitions`). Closing the generator
    stops the work.
    """
    if direction not in DIRECTIONS:
        raise InputError(f"direction must be one of {DIRECTIONS}; got {direction!r}")
    speeds = speed_grid(v_start, v_end, dv)
    if refine is not None:
        refinement_width(speeds.tolist(), refine)
    spec = bogie_sweep_spec(
        params,
        transient=transient,
        record=record,
        disturbance=disturbance,
        warm_start=warm_start,
        keep=keep,
        method=method,
        rtol=rtol,
        atol=atol,
        classify=classify,
    )
    if workers < 1:
        raise InputError(f"workers must be >= 1; got {workers}")
    owned = ProcessExecutor(workers) if executor is None and workers > 1 else None
    try:
        found: list[SweepRecord] = []
        for item in sweep_values(
            spec, speeds.tolist(), direction, executor=executor or owned, warmup=warmup
        ):
            found.append(item)
            yield item
        if refine is not None:
            yield from refine_transitions(spec, found, refine, executor=executor or owned)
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
