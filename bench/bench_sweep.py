"""Throughput of a warm-started speed sweep on 1 and 2 workers (issue 3).

A 200-speed up sweep of the reference preset, 88.0 to 97.95 m/s in 0.05 m/s steps, 3 s
transient and 5 s recording per speed: hunting with flange contact all along, on the one
attractor that a 12 mm disturbance reaches there (higher up, a chunk started cold can land on
a coexisting larger attractor, and then the chunks do different work).

The baseline, measured in the same run, is the core's single-case integration speed: the same
200 integrations (each speed's 8 s from the state it started in) back to back through
``bogie.simulate``. Prints speeds per second, simulated seconds per second, the ratio to the
time that baseline predicts, and the parallel efficiency T1 / (2 T2).

    .venv/bin/python bench/bench_sweep.py [--repeats N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import bogie
from bogie.dynamics.executors import Executor, ProcessExecutor, SerialExecutor
from bogie.dynamics.sweep import SweepRecord
from bogie.studies.sweep import sweep

PARAMS = bogie.presets.get("reference")
V_START, V_END, DV = 88.0, 97.95, 0.05
TRANSIENT, RECORD = 3.0, 5.0
DISTURBANCE = bogie.state(yw1=0.012)


def timed_sweep(executor: Executor) -> tuple[float, list[SweepRecord]]:
    started = time.perf_counter()
    records = list(
        sweep(PARAMS, V_START, V_END, DV, transient=TRANSIENT, record=RECORD,
              disturbance=DISTURBANCE, executor=executor)
    )  # fmt: skip
    return time.perf_counter() - started, records


def single_case_seconds(records: list[SweepRecord]) -> float:
    """The sweep's integrations alone: each speed's 8 s from the state it started in."""
    starts = [DISTURBANCE] + [r.final_state for r in records[:-1]]
    started = time.perf_counter()
    for record, y0 in zip(records, starts, strict=True):
        bogie.simulate(PARAMS, record.value, y0, TRANSIENT + RECORD, sample_rate=None)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()

    started = time.perf_counter()
    pool = ProcessExecutor(2)
    # Warm both workers up (a chunk each): process start, imports, cached machine code.
    list(sweep(PARAMS, 100.0, 100.3, 0.1, transient=0.1, record=0.1, executor=pool, warmup=0))
    pool_start = time.perf_counter() - started

    times = {1: np.inf, 2: np.inf}
    baseline = np.inf
    records: list[SweepRecord] = []
    for _ in range(args.repeats):
        for workers, executor in ((1, SerialExecutor()), (2, pool)):
            seconds, records = timed_sweep(executor)
            times[workers] = min(times[workers], seconds)
        baseline = min(baseline, single_case_seconds(records))
    pool.close()

    count = len(records)
    simulated = count * (TRANSIENT + RECORD)
    rate = simulated / baseline
    print(
        f"sweep: {count} speeds {V_START}..{V_END} m/s, {TRANSIENT} s transient + {RECORD} s "
        f"recording each ({simulated:.0f} simulated s); best of {args.repeats}"
    )
    print(
        f"single-case baseline: the same integrations back to back, {baseline:.2f} s "
        f"({rate:.1f} simulated s per s)"
    )
    for workers in (1, 2):
        seconds = times[workers]
        predicted = baseline / workers
        print(
            f"  {workers} worker{'s' if workers > 1 else ' '}: {seconds:6.2f} s, "
            f"{count / seconds:6.1f} speeds/s, {simulated / seconds:6.1f} simulated s per s, "
            f"{seconds / predicted:.2f} x the predicted {predicted:.2f} s"
        )
    print(f"parallel efficiency T1 / (2 T2): {times[1] / (2 * times[2]):.2f}")
    print(f"starting the 2-process pool (spawn, import, first tiny sweep): {pool_start:.2f} s")


if __name__ == "__main__":
    main()
