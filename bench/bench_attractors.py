"""Attractor maps: the ensemble engine against one-at-a-time integration, measured in the same
run, and the whole map of the issue's size.

1. Throughput on one core: the same random starts of gao2012 at 80, 100 and 130 m/s (the
   default box, rtol 1e-6, atol 1e-10), settled by the engine (``settle_many``: the starts
   integrated together a segment at a time in one compiled call, each leaving on rest, on a
   cycle seen twice, or at the 30 s budget), by the engine one start at a time (``settle``:
   a call a segment), and each integrated for the budget's 30 s, as a loop of single
   integrations classifies a start (``record_attractor``: 20 s transient, 10 s recorded, the
   sweep's way). Prints starts per CPU second of the three and the ratios, and how often the
   engine and the loop agree on the kind of motion.
2. ``--map``: the attractor map from 60 to 160 m/s in steps of 0.5 with 500 starts per speed
   (10^5 trajectories) on ``--workers`` processes: wall time and trajectories per second; with
   ``--continuation FILE.json`` (``bogie continue --preset gao2012 --v-max 160 --switch all
   --max-points 2000 --out FILE.json``), the share of the continuation's stable orbits in the
   map's range that appear, at the nearest speed of the map, as an attractor found from random
   starts (its points on the sections within 5 % of the orbit's).

    .venv/bin/python bench/bench_attractors.py [--starts N] [--map] [--workers 2]
        [--continuation FILE.json] [--out MAP.json]
"""

from __future__ import annotations

import argparse
import json
import time
from collections import Counter
from contextlib import closing
from typing import Any

import numpy as np

from bogie.dynamics.analysis import record_attractor
from bogie.dynamics.classify import PERIODIC, STATIONARY
from bogie.dynamics.ensemble import UNRESOLVED, distance, settle, settle_many
from bogie.dynamics.executors import ProcessExecutor
from bogie.model.system import BOGIE
from bogie.studies import registry
from bogie.studies.attractors import AttractorOptions
from bogie.studies.simulate import SECTIONS

SPEEDS = (80.0, 100.0, 130.0)


def throughput(starts: int) -> None:
    options = AttractorOptions(v_start=SPEEDS[0], v_end=SPEEDS[-1], dv=10.0, starts=starts)
    params = options.params.build()
    engine_time = alone_time = loop_time = 0.0
    count, agree = 0, 0
    kinds: Counter[str] = Counter()
    for index, speed in enumerate(SPEEDS):
        spec = options.ensemble(params, speed, options.scale())
        y0s = options.random_starts(index)
        settle(spec, y0s[0]), settle_many(spec, y0s[:2])  # (compiled and warm)
        began = time.process_time()
        settled = settle_many(spec, y0s)
        engine_time += time.process_time() - began
        began = time.process_time()
        alone = [settle(spec, y0) for y0 in y0s]
        alone_time += time.process_time() - began
        if any(a.state.tobytes() != b.state.tobytes() for a, b in zip(alone, settled, strict=True)):
            raise SystemExit("settle_many and settle disagree")
        began = time.process_time()
        looped = [
            record_attractor(
                BOGIE,
                spec.parameters,
                y0,
                transient=options.budget - 10.0,
                record=10.0,
                section=SECTIONS,
                keep=spec.keep,
                sample_rate=None,
                **options.integrator(),
            )
            for y0 in y0s
        ]
        loop_time += time.process_time() - began
        for one, other in zip(settled, looped, strict=True):
            kinds[one.kind] += 1
            count += 1
            agree += one.kind == other.classification.kind or (
                one.kind == UNRESOLVED and other.classification.kind not in (STATIONARY, PERIODIC)
            )
        print(
            f"  {speed:g} m/s: engine {np.mean([s.time for s in settled]):.1f} s simulated "
            f"per start on average (the loop: {options.budget:g} s)"
        )
    engine_rate, loop_rate = count / engine_time, count / loop_time
    alone_rate = count / alone_time
    print(f"engine: {engine_rate:.1f} starts per CPU second ({dict(kinds)})")
    print(f"engine, one start at a time: {alone_rate:.1f} starts per CPU second")
    print(f"loop of single integrations: {loop_rate:.1f} starts per CPU second")
    print(f"ratio (engine / loop): {engine_rate / loop_rate:.2f} per core")
    print(f"ratio (engine / engine one at a time): {engine_rate / alone_rate:.2f}")
    print(f"the kind of motion agrees in {agree} of {count} starts")


def full_map(workers: int, continuation: str | None, out: str | None) -> None:
    options = AttractorOptions(v_start=60.0, v_end=160.0, dv=0.5, starts=500)
    study = registry.get("attractors")
    began = time.perf_counter()
    with closing(ProcessExecutor(workers)) as pool:
        records = []
        for record in study.run(options, pool):
            records.append(record)
            if len(records) % 20 == 0:
                print(f"  {record['speed']:g} m/s, {time.perf_counter() - began:.0f} s")
    wall = time.perf_counter() - began
    trajectories = sum(r["starts"] for r in records)
    unresolved = sum(r["unresolved"] for r in records)
    print(
        f"map: {len(records)} speeds, {trajectories} random starts in {wall:.0f} s on "
        f"{workers} workers ({trajectories / wall:.0f} per second; {unresolved} unresolved)"
    )
    if out:
        with open(out, "w", encoding="utf-8") as file:
            json.dump(study.document(options, records), file)
    if continuation:
        coverage(records, continuation, options)


def coverage(records: list[dict[str, Any]], path: str, options: AttractorOptions) -> None:
    """The continuation's stable orbits found as attractors at the map's nearest speed."""
    with open(path, encoding="utf-8") as file:
        tree = json.load(file)
    scale = options.scale()
    orbits = [r for r in tree["branch_periodic"] if r["stable"]]
    speeds = np.array([r["speed"] for r in records])
    found, missed = 0, []
    for orbit in orbits:
        nearest = int(np.argmin(np.abs(speeds - orbit["value"])))
        if abs(speeds[nearest] - orbit["value"]) > options.dv / 2:
            continue
        first = np.column_stack([orbit["sigma1_yt"], orbit["sigma1_yw1"]])
        second = -np.column_stack([orbit["sigma2_yt"], orbit["sigma2_yw1"]])  # (mirrored)
        seen = any(
            min(
                distance(
                    (first, second),
                    (np.array(a["section1"]), np.array(a["section2"])),
                    PERIODIC,
                    scale,
                ),
                distance(
                    (second, first),
                    (np.array(a["section1"]), np.array(a["section2"])),
                    PERIODIC,
                    scale,
                ),
            )
            <= 0.05
            for a in records[nearest]["attractors"]
            if a["kind"] == PERIODIC and sum(a["members"]) > 0
        )
        found += seen
        if not seen:
            missed.append((orbit["branch"], orbit["value"]))
    total = found + len(missed)
    print(
        f"stable orbits of the continuation found from random starts: {found} of {total}"
        f" ({100 * found / max(total, 1):.1f} %)"
    )
    by_branch = Counter(branch for branch, _ in missed)
    for branch, count in sorted(by_branch.items()):
        values = [v for b, v in missed if b == branch]
        print(
            f"  missed on branch {branch}: {count} orbits, {min(values):.2f} to "
            f"{max(values):.2f} m/s"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=60, help="per speed, for the throughput")
    parser.add_argument("--map", action="store_true", help="and the whole map")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--continuation", help="bogie continue's --out, for the coverage")
    parser.add_argument("--out", help="write the map's document here")
    args = parser.parse_args()
    print(f"throughput, one core, {args.starts} starts at each of {SPEEDS} m/s (gao2012):")
    throughput(args.starts)
    if args.map:
        full_map(args.workers, args.continuation, args.out)


if __name__ == "__main__":
    main()
