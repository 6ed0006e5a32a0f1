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
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from bogie.dynamics.analysis import record_attractor
from bogie.dynamics.classify import Classification, ClassifyOptions
from bogie.dynamics.executors import Executor, SerialExecutor, Task
from bogie.dynamics.integration import DeprecatedPeaks, Outcome, Section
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
class SweepRecord(DeprecatedPeaks, Outcome):
    """The motion at one parameter value of a sweep.

    ``section1``/``section2`` hold the kept components (columns in ``SweepSpec.keep`` order) of
    the crossings during the recording time; ``section2`` is raw, not mirrored. ``amplitudes``:
    the largest |value| of each kept component over the recording time. ``status``,
    ``message`` and ``stats`` as in :class:`bogie.dynamics.integration.Outcome`.
    """

    value: float
    direction: str
    index: int  # position along this direction's path
    section1: NDArray[np.float64]
    section2: NDArray[np.float64]
    amplitudes: NDArray[np.float64]
    classification: Classification
    final_state: NDArray[np.float64]
    refined: bool = False  # computed by refine_transitions, between two values of the grid


def _record(spec: SweepSpec, value: float, state: NDArray[np.float64], direction: str,
            index: int, refined: bool = False) -> SweepRecord:  # fmt: skip
    """The motion at one value from ``state`` (warm) or the disturbance (cold)."""
    start = state if spec.warm_start else spec.disturbance
    recorded = record_attractor(
        spec.system, spec.vector(float(value)), start, transient=spec.transient,
        record=spec.record, section=spec.section, keep=spec.keep, sample_rate=None,
        classify=spec.classify, extend=True, **spec.integrator,
    )  # fmt: skip
    on1 = recorded.crossings.section == 1
    keep = list(spec.keep)
    return SweepRecord(
        value=float(value),
        direction=direction,
        index=index,
        section1=recorded.crossings.y[on1][:, keep],
        section2=recorded.crossings.y[~on1][:, keep],
        amplitudes=recorded.amplitudes[keep],
        classification=recorded.classification,
        final_state=recorded.final_state.copy(),
        refined=refined,
        **recorded.outcome(),
    )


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
    for position, value in enumerate(values):
        record = _record(spec, value, state, direction, first_index + position - record_from)
        # A failed value restarts the next one from the disturbance.
        state = record.final_state.copy() if record.success else spec.disturbance.copy()
        if position >= record_from:
            yield record


def refinement_width(values: Sequence[float], width: float) -> float:
    """``width`` validated for :func:`refine_transitions` on a grid of ``values``: finite,
    positive and above the float resolution of the values (a bisection can go no finer)."""
    largest = max((abs(float(v)) for v in values), default=1.0)
    resolution = 16 * np.finfo(float).eps * max(largest, 1.0)
    if not (math.isfinite(width) and width >= resolution):
        raise InputError(
            f"refine must be finite and at least {resolution:.3g} (the float resolution of "
            f"values near {largest:g}); got refine={width!r}"
        )
    return float(width)


def _changes(before: SweepRecord, after: SweepRecord) -> bool:
    return before.classification.label != after.classification.label


def refine_transition(
    spec: SweepSpec, before: SweepRecord, after: SweepRecord, width: float, changes: int = 3
) -> Iterator[SweepRecord]:
    """Bisect the values between two consecutive records of one direction's path whose
    classifications differ, until the change lies within ``width``: each midpoint is
    warm-started from the attractor on the side the path comes from (``before``, as the sweep
    followed it), and replaces the end of the bracket whose classification it has. Further
    changes found between there and ``after`` (other kinds of motion in between) are located
    the same way, ``changes`` of them in all (a chaotic range has windows without end)."""
    low, high = before, after
    while abs(high.value - low.value) > width:
        middle = 0.5 * (low.value + high.value)
        record = _record(spec, middle, low.final_state, low.direction, low.index, refined=True)
        yield record
        if _changes(low, record):
            high = record
        else:
            low = record
    if changes > 1 and high is not after and _changes(high, after):
        yield from refine_transition(spec, high, after, width, changes - 1)


_END = None  # the last item of a refinement task


def _refine_task(
    spec: SweepSpec, before: SweepRecord, after: SweepRecord, width: float
) -> Iterator[SweepRecord | None]:
    yield from refine_transition(spec, before, after, width)
    yield _END


def refine_transitions(
    spec: SweepSpec,
    records: Sequence[SweepRecord],
    width: float,
    *,
    executor: Executor | None = None,
) -> Iterator[SweepRecord]:
    """The records that locate every classification change of a sweep to ``width`` (see
    :func:`refine_transition`), for each direction; the changes are shared among the
    executor's workers. Records come change by change, in path order (so the same ones in the
    same order whatever the workers: a resumed job skips those it has)."""
    width = refinement_width([r.value for r in records], width)
    executor = executor or SerialExecutor()
    pairs = []
    for name in ("up", "down"):
        path = sorted((r for r in records if r.direction == name and not r.refined),
                      key=lambda r: r.index)  # fmt: skip
        pairs += [(a, b) for a, b in itertools.pairwise(path) if _changes(a, b)]
    if not pairs:
        return
    stream = executor.stream([Task(_refine_task, (spec, a, b, width)) for a, b in pairs])
    waiting: dict[int, list[SweepRecord | None]] = {}
    current = 0
    try:
        for index, item in stream:
            waiting.setdefault(index, []).append(item)
            while waiting.get(current):
                record = waiting[current].pop(0)
                if record is _END:
                    del waiting[current]
                    current += 1
                else:
                    yield record
    finally:
        close = getattr(stream, "close", None)
        if close is not None:
            close()


def _follow_task(
    spec: SweepSpec, values: tuple[float, ...], direction: str, first_index: int, record_from: int
) -> Iterator[SweepRecord]:
    return follow(spec, values, direction, first_index, record_from)


class Chunk(NamedTuple):
    """A contiguous piece of a sweep's path: its values preceded by ``warmup`` values before
    its range (which warm the attractor up), and the path index of its first own value."""

    values: tuple[float, ...]
    first_index: int
    warmup: int


def plan_chunks(path: Sequence[float], chunks: int, warmup: int) -> list[Chunk]:
    """Split ``path`` into ``chunks`` contiguous pieces."""
    chunks = max(1, min(chunks, len(path)))
    bounds = np.linspace(0, len(path), chunks + 1).round().astype(int)
    plan = []
    for start, stop in itertools.pairwise(bounds):
        lead = min(warmup, start)
        plan.append(Chunk(tuple(path[start - lead : stop]), int(start), int(lead)))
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
        for chunk in plan_chunks(path, per_direction, warmup):
            tasks.append(Task(_follow_task, (spec, chunk.values, name, chunk.first_index,
                                             chunk.warmup)))  # fmt: skip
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
