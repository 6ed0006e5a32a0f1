"""Path-following parameter sweeps of any system: follow the attractor from one parameter value
to the next, collect its points on a section pair, classify them.

At each value the system is integrated for a transient (discarded) and then for a recording time
in which the section crossings are kept. With a warm start the end state at one value starts the
next (the attractor is followed, as the resultant-bifurcation-diagram method prescribes); with a
cold start every value starts from the same disturbance (to find coexisting attractors).

:func:`sweep_values` splits each direction's path into contiguous chunks run by an executor; a
chunk after the first starts ``warmup`` values before its range, so that where the attractor is
unique its records match the sequential sweep. With one chunk it is the sequential sweep.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bogie.dynamics.analysis import record_attractor
from bogie.dynamics.classify import Classification, ClassifyOptions
from bogie.dynamics.executors import Executor, SerialExecutor, Task
from bogie.dynamics.integration import Section, StepStatistics
from bogie.dynamics.system import System
from bogie.errors import InputError

DIRECTIONS = ("up", "down", "both")


@dataclass(frozen=True)
class SweepSpec:
    """Everything one value of a sweep needs (picklable: sent to worker processes)."""

    system: System
    base_vector: NDArray[np.float64]  # the parameter vector, of which one entry is swept
    parameter_index: int
    disturbance: NDArray[np.float64]  # initial state of a cold start
    transient: float  # discarded time per value
    record: float  # recorded time per value
    section: Section
    keep: tuple[int, ...]  # state components kept at each crossing
    warm_start: bool = True
    integrator: dict[str, Any] = field(default_factory=dict)  # options of integrate()
    classify: ClassifyOptions = field(default_factory=ClassifyOptions)

    def __post_init__(self) -> None:
        n = self.system.dimension
        for name in ("transient", "record"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"{name} must be finite and >= 0 s; got {name}={value!r}")
        if self.record <= 0:
            raise InputError(f"record must be > 0 s; got record={self.record!r}")
        if not self.keep or any(not 0 <= k < n for k in self.keep):
            raise InputError(f"keep must name state components in [0, {n}); got {self.keep}")
        if not 0 <= self.parameter_index < self.base_vector.size:
            raise InputError(f"parameter_index out of range: {self.parameter_index}")
        if self.system.symmetry is None:
            raise InputError(f"system {self.system.name!r} has no symmetry map for R(Sigma2)")

    def vector(self, value: float) -> NDArray[np.float64]:
        vector = self.base_vector.copy()
        vector[self.parameter_index] = value
        return vector


@dataclass(frozen=True)
class SweepRecord:
    """The motion at one parameter value of a sweep.

    ``section1``/``section2`` hold the kept components (columns in ``SweepSpec.keep`` order) of
    the crossings during the recording time; ``section2`` is raw, not mirrored. ``peaks`` is the
    amplitude (largest |value|) of each kept component over the recording time.
    """

    value: float
    direction: str
    index: int  # position along this direction's path
    section1: NDArray[np.float64]
    section2: NDArray[np.float64]
    peaks: NDArray[np.float64]
    classification: Classification
    stats: StepStatistics
    status: str
    message: str
    final_state: NDArray[np.float64]

    @property
    def success(self) -> bool:
        return self.status == "success"


def follow(
    spec: SweepSpec,
    values: Sequence[float],
    direction: str,
    first_index: int = 0,
    record_from: int = 0,
) -> Iterator[SweepRecord]:
    """Sweep ``values`` in the given order; yield records from position ``record_from`` on
    (earlier values warm the attractor up), indexed from ``first_index``."""
    state = spec.disturbance.copy()
    keep = list(spec.keep)
    for position, value in enumerate(values):
        if not spec.warm_start:
            state = spec.disturbance.copy()
        recorded = record_attractor(
            spec.system, spec.vector(float(value)), state, transient=spec.transient,
            record=spec.record, section=spec.section, keep=spec.keep, sample_rate=None,
            classify=spec.classify, **spec.integrator,
        )  # fmt: skip
        on1 = recorded.crossings.section == 1
        # A failed value restarts the next one from the disturbance.
        state = recorded.final_state.copy() if recorded.success else spec.disturbance.copy()
        if position >= record_from:
            yield SweepRecord(
                value=float(value),
                direction=direction,
                index=first_index + position - record_from,
                section1=recorded.crossings.y[on1][:, keep],
                section2=recorded.crossings.y[~on1][:, keep],
                peaks=recorded.peaks[keep],
                classification=recorded.classification,
                stats=recorded.stats,
                status=recorded.status,
                message=recorded.message,
                final_state=recorded.final_state.copy(),
            )


def _follow_task(
    spec: SweepSpec, values: tuple[float, ...], direction: str, first_index: int, record_from: int
) -> Iterator[SweepRecord]:
    return follow(spec, values, direction, first_index, record_from)


def plan_chunks(
    path: Sequence[float], chunks: int, warmup: int
) -> list[tuple[tuple[float, ...], int, int]]:
    """Split ``path`` into ``chunks`` contiguous pieces: (values with warm-up, first index,
    number of warm-up values)."""
    chunks = max(1, min(chunks, len(path)))
    bounds = np.linspace(0, len(path), chunks + 1).round().astype(int)
    plan = []
    for start, stop in itertools.pairwise(bounds):
        lead = min(warmup, start)
        plan.append((tuple(path[start - lead : stop]), int(start), int(lead)))
    return plan


def sweep_values(
    spec: SweepSpec,
    values: Sequence[float],
    direction: str = "up",
    *,
    executor: Executor | None = None,
    chunks_per_direction: int | None = None,
    warmup: int = 3,
) -> Iterator[SweepRecord]:
    """Sweep the grid ``values`` (any order; "up" runs it increasing, "down" decreasing, "both"
    both, in parallel where the executor has the workers). Records come in path order within
    each direction; the two directions interleave."""
    if direction not in DIRECTIONS:
        raise InputError(f"direction must be one of {DIRECTIONS}; got {direction!r}")
    if warmup < 0:
        raise InputError(f"warmup must be >= 0; got {warmup}")
    grid = sorted(float(v) for v in values)
    if not grid:
        raise InputError("the sweep has no values")
    executor = executor or SerialExecutor()
    directions = ["up", "down"] if direction == "both" else [direction]
    # One chunk per worker: each further chunk costs ``warmup`` extra values and a cold start,
    # whose transient may even settle on another attractor where several coexist (measured on
    # the bogie: 2 chunks on 2 workers 1.74 s, 4 chunks 1.90 s, 6 chunks 2.28 s).
    per_direction = chunks_per_direction or max(1, executor.workers // len(directions))
    tasks: list[Task] = []
    task_direction: list[str] = []
    for name in directions:
        path = grid if name == "up" else grid[::-1]
        for chunk_values, first_index, lead in plan_chunks(path, per_direction, warmup):
            tasks.append(Task(_follow_task, (spec, chunk_values, name, first_index, lead)))
            task_direction.append(name)

    pending: dict[str, dict[int, SweepRecord]] = {name: {} for name in directions}
    next_index = dict.fromkeys(directions, 0)
    stream = executor.stream(tasks)
    try:
        for _, record in stream:
            waiting = pending[record.direction]
            waiting[record.index] = record
            while next_index[record.direction] in waiting:
                yield waiting.pop(next_index[record.direction])
                next_index[record.direction] += 1
    finally:
        close = getattr(stream, "close", None)
        if close is not None:
            close()
