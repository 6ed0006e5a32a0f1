"""How each job kind runs: the core's study generators, turned into records (JSON-ready
dictionaries, one per stream event) and run through an executor.

A sweep hands its chunks to the executor (they run in parallel), a calibration its
evaluations; the other kinds are one task each. Every kind can resume after the records
already stored (``done``):

- a sweep continues each direction after its last stored speed, warm-started from that
  record's final state; its refinement (``refine``) is recomputed from the grid's records and
  the stored refinement records are skipped;
- a continuation is deterministic, so it is recomputed and the stored points are skipped;
- an analysis or a Lyapunov job has a single record: done, or run again.

Records:

- sweep: a ``bogie.sweep`` record (``bogie.studies.sweep`` module docstring);
- continuation: ``{"type": "hopf", ...}`` first (the Hopf point, its type and l1), then
  ``{"type": "stationary", "value": V, "eigenvalues": [[re, im], ...], "critical": [re, im],
  "rightmost": ..., "stable": ..., "state": [...]}`` per speed of the root locus, then the
  tree of periodic branches: ``branch``, ``orbit`` (one per point, with its branch id and
  special point) and ``branch_end`` records (``bogie.studies.branches``);
- analysis: the ``bogie.analysis`` document; lyapunov: the ``bogie.lyapunov`` document;
- calibration: ``{"type": "evaluation", ...}`` per model evaluation, the first (at the base
  values) made when the job is submitted, then ``{"type": "calibration", ...}``, the result
  (``bogie.studies.calibrate``); the optimiser runs on the job thread, the evaluations on the
  pool; deterministic, so resumed from the stored evaluations.

A numerical failure fails an analysis, a Lyapunov or a continuation job (with the reason; an
analysis keeps its record). In a sweep it is data: that speed's record says so, the next speed
starts again from the disturbance, and the job goes on.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from app.jobs.specs import (
    AnalysisJobCreate,
    CalibrationJobCreate,
    ContinuationJobCreate,
    JobSpec,
    LyapunovJobCreate,
    SweepJobCreate,
    initial_state,
)
from bogie.dynamics.executors import Executor, Task
from bogie.dynamics.sweep import SweepRecord, refine_transitions, sweep_values
from bogie.errors import IntegrationError
from bogie.studies.analyze import analyze, lyapunov_exponents
from bogie.studies.branches import tree_records
from bogie.studies.continuation import branch_settings, start_from_hopf
from bogie.studies.stationary import hopf_point, hopf_record, stationary_records
from bogie.studies.sweep import bogie_sweep_spec, record_from_dict, record_to_dict, speed_grid

Record = dict[str, Any]


def run_job(spec: JobSpec, executor: Executor, done: Sequence[Record] = ()) -> Iterator[Record]:
    """The records of the job ``spec`` that follow the stored ones ``done``."""
    if isinstance(spec, SweepJobCreate):
        yield from _sweep_records(spec, executor, done)
        return
    if isinstance(spec, CalibrationJobCreate):
        yield from _calibration_records(spec, executor, done)
        return
    task: Callable[[Any, int], Iterator[Record]] = {  # type: ignore[assignment]
        ContinuationJobCreate: _continuation_task,
        AnalysisJobCreate: _analysis_task,
        LyapunovJobCreate: _lyapunov_task,
    }[type(spec)]
    stream = executor.stream([Task(task, (spec, len(done)))])
    try:
        for _, record in stream:
            yield record
    finally:
        getattr(stream, "close", lambda: None)()


def _sweep_records(
    spec: SweepJobCreate, executor: Executor, done: Sequence[Record]
) -> Iterator[Record]:
    base = bogie_sweep_spec(
        spec.params.build(), transient=spec.transient, record=spec.record,
        disturbance=initial_state(spec.disturbance), warm_start=spec.warm_start, keep=spec.keep,
        method=spec.method, rtol=spec.rtol, atol=spec.atol, classify=spec.classify_options(),
    )  # fmt: skip
    grid = speed_grid(spec.v_start, spec.v_end, spec.dv).tolist()
    keep = tuple(spec.keep)
    stored_grid = [r for r in done if not r.get("refined")]
    computed: list[SweepRecord] = [record_from_dict(r, keep) for r in stored_grid]
    # Resume each direction after its stored records, one direction after the other.
    if not done:
        for record in sweep_values(base, grid, spec.direction, executor=executor,
                                   warmup=spec.warmup):  # fmt: skip
            computed.append(record)
            yield record_to_dict(record, keep)
    else:
        for name in ["up", "down"] if spec.direction == "both" else [spec.direction]:
            stored = [r for r in stored_grid if r["direction"] == name]
            path = sorted(grid, reverse=(name == "down"))
            remaining = path[len(stored) :]
            if not remaining:
                continue
            resumed = base
            if stored and spec.warm_start and stored[-1]["status"] == "success":
                resumed = replace(base, disturbance=np.array(stored[-1]["final_state"]))
            for record in sweep_values(resumed, remaining, name, executor=executor,
                                       warmup=spec.warmup):  # fmt: skip
                record = replace(record, index=record.index + len(stored))
                computed.append(record)
                yield record_to_dict(record, keep)
    if spec.refine is not None:
        # Deterministic given the grid's records: recomputed, the stored ones skipped.
        skip = len(done) - len(stored_grid)
        refined = refine_transitions(base, computed, spec.refine, executor=executor)
        for record in itertools.islice(refined, skip, None):
            yield record_to_dict(record, keep)


def _continuation_task(spec: ContinuationJobCreate, skip: int) -> Iterator[Record]:
    """In a worker: the Hopf point, then the branch; the first ``skip`` records are left out
    (the computation is deterministic: they equal the stored ones)."""
    return itertools.islice(_continuation_records(spec), skip, None)


def _continuation_records(spec: ContinuationJobCreate) -> Iterator[Record]:
    params = spec.params.build()
    hopf = hopf_point(params, spec.v_min, spec.v_max)
    yield hopf_record(params, hopf)
    yield from stationary_records(params, spec.v_min, spec.v_max, spec.locus_step)
    settings = branch_settings(spec.v_min, spec.v_max, spec.max_points)
    start = start_from_hopf(params, v_min=spec.v_min, v_max=spec.v_max,
                            amplitude=spec.amplitude, hopf=hopf, settings=settings)  # fmt: skip
    yield from tree_records(params, start, settings, switch=spec.switch)


def _analysis_task(spec: AnalysisJobCreate, skip: int) -> Iterator[Record]:
    if skip:
        return
    analysis = analyze(
        spec.params.build(), spec.speed, initial_state(spec.disturbance),
        transient=spec.transient, record=spec.record, sample_rate=spec.sample_rate,
        components=spec.components, spectrum_component=spec.spectrum_component,
        spectrum_method=spec.spectrum_method,
        lyapunov=spec.lyapunov, lyapunov_interval=spec.interval, lyapunov_check=spec.check,
        method=spec.method, rtol=spec.rtol, atol=spec.atol,
    )  # fmt: skip
    yield analysis.to_dict()  # kept, with what was computed before a failure
    if not analysis.record.success:
        raise IntegrationError(f"the integration at {spec.speed} m/s failed: "
                               f"{analysis.record.message}")  # fmt: skip


def _lyapunov_task(spec: LyapunovJobCreate, skip: int) -> Iterator[Record]:
    if skip:
        return
    yield lyapunov_exponents(
        spec.params.build(), spec.speed, initial_state(spec.disturbance), count=spec.count,
        transient=spec.transient, duration=spec.duration, interval=spec.interval,
        check=spec.check, method=spec.method, rtol=spec.rtol, atol=spec.atol,
    )  # fmt: skip


def _calibration_records(
    spec: CalibrationJobCreate, executor: Executor, done: Sequence[Record]
) -> Iterator[Record]:
    """In the job thread: the optimiser, its evaluations on the executor (the Jacobian's
    columns in parallel). Deterministic: the stored evaluations are taken, not made again,
    and come first in the stream (they are skipped here)."""
    stream = spec.request().run(executor, resume=done)
    for item in itertools.islice(stream, len(done), None):
        yield item.as_dict()
