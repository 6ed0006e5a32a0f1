"""Throughput of a warm-started speed sweep on 1 and 2 workers, where the attractor is unique
and where a parallel chunk's seam is recomputed on the true path.

Unique: a 200-speed up sweep of the reference preset, 88.0 to 97.95 m/s in 0.05 m/s steps, 3 s
transient and 5 s recording per speed: hunting with flange contact all along, on the one
attractor that a 12 mm disturbance reaches there; the second chunk's seam matches at its first
speed. Recomputed: gao2012 140 -> 110 m/s down in steps of 0.5 from 1 mm: the true path stays
on period 3 down to 117 m/s, the second chunk started cold finds period 1, and its speeds are
computed again on the true path until the two meet (112.5 m/s).

The baseline, measured in the same run, is the core's single-case integration speed: the same
integrations (each speed's 8 s from the state it started in) back to back through
``bogie.simulate``. Prints speeds per second, simulated seconds per second, the ratio to the
time that baseline predicts, the parallel efficiency T1 / (2 T2), and which speeds of each
chunk ran again on the true path (serially, after the chunks).

    .venv/bin/python bench/bench_sweep.py [--repeats N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import bogie
from bogie.dynamics.executors import Executor, ProcessExecutor, SerialExecutor
from bogie.dynamics.sweep import SweepRecord, carried_state
from bogie.studies.sweep import SweepOptions, SweepResult, sweep

TRANSIENT, RECORD = 3.0, 5.0
CASES = {
    "unique attractor": (bogie.presets.get("reference"), 88.0, 97.95, 0.05, bogie.state(yw1=0.012)),
    "seam recomputed": (bogie.presets.get("gao2012"), 140.0, 110.0, -0.5, bogie.state(yw1=1e-3)),
}


def timed_sweep(case: str, executor: Executor) -> tuple[float, list[SweepRecord]]:
    params, v_start, v_end, dv, disturbance = CASES[case]
    started = time.perf_counter()
    records = list(
        sweep(
            params,
            SweepOptions(
                v_start=v_start,
                v_end=v_end,
                dv=dv,
                direction="up" if dv > 0 else "down",
                transient=TRANSIENT,
                record=RECORD,
            ),
            disturbance,
            executor=executor,
        )
    )
    return time.perf_counter() - started, records


def single_case_seconds(case: str, records: list[SweepRecord]) -> float:
    """The sweep's integrations alone: each speed's 8 s from the state it started in."""
    params, *_, disturbance = CASES[case]
    starts = [disturbance] + [carried_state(r) for r in records[:-1]]
    started = time.perf_counter()
    for record, y0 in zip(records, starts, strict=True):
        bogie.simulate(params, record.value, y0, TRANSIENT + RECORD, sample_rate=0)
    return time.perf_counter() - started


def report(
    case: str, times: dict[int, float], baseline: float, records: list[SweepRecord], repeats: int
) -> None:
    count = len(records)
    simulated = count * (TRANSIENT + RECORD)
    print(
        f"{case}: {count} speeds {records[0].value:g}..{records[-1].value:g} m/s, "
        f"{TRANSIENT} s transient + {RECORD} s recording each ({simulated:.0f} simulated s); "
        f"best of {repeats}"
    )
    print(
        f"  single-case baseline: the same integrations back to back, {baseline:.2f} s "
        f"({simulated / baseline:.1f} simulated s per s)"
    )
    for workers in (1, 2):
        seconds = times[workers]
        predicted = baseline / workers
        print(
            f"  {workers} worker{'s' if workers > 1 else ' '}: {seconds:6.2f} s, "
            f"{count / seconds:6.1f} speeds/s, {simulated / seconds:6.1f} simulated s per s, "
            f"{seconds / predicted:.2f} x the predicted {predicted:.2f} s"
        )
    print(f"  parallel efficiency T1 / (2 T2): {times[1] / (2 * times[2]):.2f}")
    result = SweepResult(bogie.presets.get("reference"), records=records)
    for chunk in result.chunks():
        print(
            f"  chunk {chunk['chunk']} from {chunk['first_speed']:g} m/s: {chunk['speeds']} "
            f"speeds, {chunk['recomputed']} of them run again on the true path"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()

    started = time.perf_counter()
    pool = ProcessExecutor(2)
    # Warm both workers up (a chunk each): process start, imports, cached machine code.
    list(
        sweep(
            CASES["unique attractor"][0],
            SweepOptions(v_start=100.0, v_end=100.3, dv=0.1, transient=0.1, record=0.1, warmup=0),
            executor=pool,
        )
    )
    pool_start = time.perf_counter() - started

    for case in CASES:
        times = {1: np.inf, 2: np.inf}
        baseline = np.inf
        records: list[SweepRecord] = []
        for _ in range(args.repeats):
            for workers, executor in ((1, SerialExecutor()), (2, pool)):
                seconds, records = timed_sweep(case, executor)
                times[workers] = min(times[workers], seconds)
            baseline = min(baseline, single_case_seconds(case, records))
        report(case, times, baseline, records, args.repeats)
    pool.close()
    print(f"starting the 2-process pool (spawn, import, first tiny sweep): {pool_start:.2f} s")


if __name__ == "__main__":
    main()
