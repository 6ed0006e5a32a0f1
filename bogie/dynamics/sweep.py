"""Path-following parameter sweeps of any system: follow the attractor from one parameter value
to the next, collect its points on a section pair, classify them.

At each value the system is integrated for a transient (discarded) and then for a recording time
in which the section crossings are kept. With a warm start the end state at one value starts the
next (the attractor is followed, as the resultant-bifurcation-diagram method prescribes); with a
cold start every value starts from the same disturbance (to find coexisting attractors).

:func:`sweep_values` splits each direction's path into contiguous chunks run by an executor; a
chunk after the first starts speculatively ``warmup`` values before its range, and its seam is
then checked against the true path and recomputed where the two differ, so that the records are
those of the sequential sweep whatever the number of workers. With one chunk it is the
sequential sweep.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import Any, Literal, NamedTuple, get_args

import numpy as np
from numpy.typing import NDArray

from bogie.dynamics.analysis import record_attractor
from bogie.dynamics.classify import (
    PERIODIC,
    STATIONARY,
    Classification,
    ClassifyOptions,
    hausdorff,
)
from bogie.dynamics.executors import Executor, SerialExecutor, Task
from bogie.dynamics.integration import DeprecatedPeaks, Outcome, Section
from bogie.dynamics.system import System
from bogie.errors import InputError

Direction = Literal["up", "down", "both"]  # (the sweep options' type too)
DIRECTIONS: tuple[str, ...] = get_args(Direction)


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
    # The state the path hands to the next value: at the last Sigma1 crossing, so that where
    # the previous value's integration happened to stop on the orbit (its phase) does not
    # decide what the next value does (measured on gao2012: a start 0.05 s further along the
    # cycle at 99.5 m/s changed the motion at 125.5 and 132-137 m/s); the final state where the
    # motion does not cross Sigma1.
    carried_state: NDArray[np.float64] | None = None
    chunk: int = 0  # which of its direction's parallel chunks computed it (0: the first)
    recomputed: bool = False  # on the true path after its chunk's speculative start (a seam)
    period: float | None = None  # [s] of a periodic motion (analysis.cycle_period)


def _record(
    spec: SweepSpec,
    value: float,
    state: NDArray[np.float64],
    direction: str,
    index: int,
    refined: bool = False,
) -> SweepRecord:
    """The motion at one value from ``state`` (warm) or the disturbance (cold)."""
    start = state if spec.warm_start else spec.disturbance
    recorded = record_attractor(
        spec.system,
        spec.vector(float(value)),
        start,
        transient=spec.transient,
        record=spec.record,
        section=spec.section,
        keep=spec.keep,
        sample_rate=None,
        classify=spec.classify,
        extend=True,
        **spec.integrator,
    )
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
        carried_state=(recorded.crossings.y[on1][-1] if on1.any() else recorded.final_state).copy(),
        refined=refined,
        period=recorded.period,
        **recorded.outcome(),
    )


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
        record = _record(spec, middle, carried_state(low), low.direction, low.index, refined=True)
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
        path = sorted(
            (r for r in records if r.direction == name and not r.refined), key=lambda r: r.index
        )
        pairs += [(a, b) for a, b in itertools.pairwise(path) if _changes(a, b)]
    if not pairs:
        return
    tasks = [Task(_refine_task, (spec, a, b, width)) for a, b in pairs]
    waiting: dict[int, list[SweepRecord | None]] = {}
    current = 0
    with _streamed(executor, tasks) as stream:
        for index, item in stream:
            waiting.setdefault(index, []).append(item)
            while waiting.get(current):
                record = waiting[current].pop(0)
                if record is _END:
                    del waiting[current]
                    current += 1
                else:
                    yield record


# How far apart two records' section points may lie, relative to the motion's amplitude, for a
# speculative chunk to be taken as on the true path (see seam_distance). Measured on both
# presets at the default tolerances (DOP853, rtol 1e-8, atol 1e-12), 60 -> 140 m/s up and
# 140 -> 110 down in steps of 0.5, 2, 4 and 8 chunks: a seam on one periodic attractor matched
# at 2.8e-14 to 3.3e-11; a true path still converging onto the speculative one's cycle missed
# by 6e-9 and 1.6e-9, then matched at 4.9e-10; on other attractors the misses were 4e-5 and
# more. A looser integration only costs recomputed values.
SEAM_TOLERANCE = 1e-9


def _next_start(spec: SweepSpec, record: SweepRecord) -> NDArray[np.float64]:
    """The state the path carries from ``record`` to the next value (a failed value restarts
    the next one from the disturbance)."""
    if not record.success:
        return spec.disturbance.copy()
    return carried_state(record)


def carried_state(record: SweepRecord) -> NDArray[np.float64]:
    """The state ``record`` hands to the next value of its path (see ``carried_state``)."""
    carried = record.final_state if record.carried_state is None else record.carried_state
    return carried.copy()


def follow(
    spec: SweepSpec,
    values: Sequence[float],
    direction: str,
    first_index: int = 0,
    record_from: int = 0,
    start: NDArray[np.float64] | None = None,
    chunk: int = 0,
) -> Iterator[SweepRecord]:
    """Sweep ``values`` in the given order from ``start`` (default: the disturbance); yield
    records from position ``record_from`` on (earlier values warm the attractor up), indexed
    from ``first_index`` and marked as computed by ``chunk``."""
    state = spec.disturbance.copy() if start is None else start.copy()
    for position, value in enumerate(values):
        record = _record(spec, value, state, direction, first_index + position - record_from)
        state = _next_start(spec, record)
        if position >= record_from:
            yield replace(record, chunk=chunk)


def seam_distance(a: SweepRecord, b: SweepRecord) -> float:
    """How far two records of one value lie from showing the same motion: the Hausdorff
    distance of their Sigma1 point sets and of their Sigma2 point sets (both: the two differ
    where the motion is asymmetric), each component relative to its larger amplitude in the two
    (a component nearly at rest in one and larger in the other differs by its whole size: that
    residual is what a path carries over a symmetry breaking), or, with no crossings, of their
    final states. Infinite unless both succeeded with one classification that can be compared
    point by point: periodic or stationary. Irregular and transient motion never matches (two
    samples of a chaotic set are never close point by point; an unsettled motion is not yet
    the attractor), so a seam there is always recomputed. A stationary motion matches only
    where its residual oscillations match: their size sets how soon the path hunts where the
    zero solution loses its stability."""
    if not (a.success and b.success) or a.classification.label != b.classification.label:
        return math.inf
    if a.classification.kind not in (PERIODIC, STATIONARY):
        return math.inf
    if len(a.section1) + len(a.section2) + len(b.section1) + len(b.section2) == 0:
        scale = np.maximum(np.abs(a.final_state), np.abs(b.final_state))
        difference = np.abs(a.final_state - b.final_state)
        return float(
            np.max(np.divide(difference, scale, out=np.zeros_like(scale), where=scale > 0))
        )
    scale = np.maximum(a.amplitudes, b.amplitudes)
    if not np.all(np.isfinite(scale)):
        return math.inf
    scale = np.where(scale > 0, scale, 1.0)  # (a component at rest in both: its points are 0)
    return max(
        hausdorff(a.section1 / scale, b.section1 / scale),
        hausdorff(a.section2 / scale, b.section2 / scale),
    )


def _speculative_task(
    spec: SweepSpec, chunk: Chunk, direction: str, number: int
) -> Iterator[SweepRecord]:
    return follow(spec, chunk.values, direction, chunk.first_index, chunk.warmup, chunk=number)


def _rejoin_task(
    spec: SweepSpec,
    start: NDArray[np.float64],
    speculative: Sequence[SweepRecord],
    tolerance: float,
) -> Iterator[tuple[SweepRecord, bool]]:
    """Follow the true path from ``start`` over the values of a speculative chunk's records,
    yielding each true record and whether it shows the motion the speculative one showed;
    stop at the first that does (from there on the two paths are one)."""
    state = start.copy()
    for guess in speculative:
        record = _record(spec, guess.value, state, guess.direction, guess.index)
        rejoined = seam_distance(record, guess) <= tolerance
        yield replace(record, chunk=guess.chunk, recomputed=True), rejoined
        if rejoined:
            return
        state = _next_start(spec, record)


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


@contextmanager
def _streamed(executor: Executor, tasks: Sequence[Task]) -> Iterator[Iterator[tuple[int, Any]]]:
    """The executor's stream of ``tasks``, closed (its work cancelled) when left early."""
    stream = executor.stream(tasks)
    try:
        yield stream
    finally:
        close = getattr(stream, "close", None)
        if close is not None:
            close()


class _PathOrder:
    """Releases final records of each direction in path order."""

    def __init__(self, directions: Sequence[str]) -> None:
        self._waiting: dict[str, dict[int, SweepRecord]] = {name: {} for name in directions}
        self._next = dict.fromkeys(directions, 0)

    def add(self, record: SweepRecord) -> Iterator[SweepRecord]:
        waiting = self._waiting[record.direction]
        waiting[record.index] = record
        while self._next[record.direction] in waiting:
            yield waiting.pop(self._next[record.direction])
            self._next[record.direction] += 1


def chunk_count(workers: int, directions: int) -> int:
    """The chunks of each direction's path on ``workers``: one chunk per worker, since each
    further chunk costs ``warmup`` extra values and at least one value recomputed on the true
    path (measured on the bogie: 2 chunks on 2 workers 1.74 s, 4 chunks 1.90 s, 6 chunks
    2.28 s, before the seams were checked)."""
    return max(1, workers // directions)


def sweep_values(
    spec: SweepSpec,
    values: Sequence[float],
    direction: str = "up",
    *,
    executor: Executor | None = None,
    chunks_per_direction: int | None = None,
    warmup: int = 3,
    tolerance: float = SEAM_TOLERANCE,
) -> Iterator[SweepRecord]:
    """Sweep the grid ``values`` (any order; "up" runs it increasing, "down" decreasing, "both"
    both, side by side where the executor has the workers). Records come in path order within
    each direction; the two directions interleave.

    Parallelism never changes the path: each direction's path is split into contiguous chunks
    run at once, the first from the disturbance, the others speculatively, from the disturbance
    ``warmup`` values before their range. Then, seam by seam in path order, the true path is
    followed from the end of the chunk before over the speculative chunk's values until a record
    shows the motion the speculative one showed (:func:`seam_distance` within ``tolerance``):
    the true records up to there replace the speculative ones (marked ``recomputed``), the
    speculative ones after it stand. A chaotic seam never matches, so its chunk is recomputed
    whole. A speculative record is yielded only once its seam is settled (held back, never
    replaced after it was yielded). Cold sweeps (no warm start) have no path: their chunks are
    final as they are."""
    if direction not in DIRECTIONS:
        raise InputError(f"direction must be one of {DIRECTIONS}; got {direction!r}")
    if warmup < 0:
        raise InputError(f"warmup must be >= 0; got {warmup}")
    grid = sorted(float(v) for v in values)
    if not grid:
        raise InputError("the sweep has no values")
    executor = executor or SerialExecutor()
    directions = ["up", "down"] if direction == "both" else [direction]
    per_direction = chunks_per_direction or chunk_count(executor.workers, len(directions))
    plans = {
        name: plan_chunks(grid if name == "up" else grid[::-1], per_direction, warmup)
        for name in directions
    }
    tasks = [
        (name, number, chunk) for name in directions for number, chunk in enumerate(plans[name])
    ]

    order = _PathOrder(directions)
    held: dict[tuple[str, int], list[SweepRecord]] = {}
    path_end: dict[str, SweepRecord] = {}  # the last record of each path that is final
    speculative = [
        Task(_speculative_task, (spec, chunk, name, number)) for name, number, chunk in tasks
    ]
    with _streamed(executor, speculative) as stream:
        for index, record in stream:
            name, number, _ = tasks[index]
            if number == 0 or not spec.warm_start:
                path_end[name] = record  # (a task's records come in order)
                yield from order.add(record)
            else:
                held.setdefault((name, number), []).append(record)
    if not spec.warm_start:
        return

    seams = dict.fromkeys(directions, 1)
    while any(seams[name] < len(plans[name]) for name in directions):
        rejoining = [name for name in directions if seams[name] < len(plans[name])]
        rejoins = [
            Task(
                _rejoin_task,
                (spec, _next_start(spec, path_end[name]), held[(name, seams[name])], tolerance),
            )
            for name in rejoining
        ]
        rejoined_at: dict[str, int] = {}
        with _streamed(executor, rejoins) as stream:
            for index, (record, rejoined) in stream:
                name = rejoining[index]
                path_end[name] = record
                yield from order.add(record)
                if rejoined:
                    rejoined_at[name] = record.index
        for name in rejoining:
            rest = [
                r
                for r in held.pop((name, seams[name]))
                if r.index > rejoined_at.get(name, math.inf)
            ]
            for record in rest:
                path_end[name] = record
                yield from order.add(record)
            seams[name] += 1
