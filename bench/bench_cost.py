"""The studies' cost models (``cost(options, workers)`` in each ``bogie/studies/*/study.py``,
the constants in ``bogie.studies.cost``) against measured CPU time: for each study, each
request below is run in this process (its CPU time, ``time.process_time``: the load of other
processes makes the wall time meaningless) and compared with its estimate; each should lie within a
factor 2 of it. The grid is the speed grid from the speed floor to 300 m/s, both presets, from a
small and a large disturbance (stationary and hunting motion), with the options the models
count: the method, the tolerances, the sample rate, the Lyapunov vectors and interval, a
sweep's parallel chunks (their warm-up speeds, run here one after the other). Then a sweep's
refinement (over speeds where the motion changes, both presets), the stationary solution, the
continuation (its default request on both presets, from 60 m/s, and one of 700 points) and
the calibration (one evaluation, for targets that need no branch, the fold C, and D).

Each line: the study, the request, measured CPU seconds, the estimate, measured / estimate,
and "ok" within a factor 2 ("OVER": the estimate is less than half the measurement, "under":
more than twice it), then the same corrected for the load. The load is the baseline's: one
request measured before each speed, its CPU time over its time in the run the constants were
calibrated from (CPU time rises with the load too, if far less than wall time). The summary
gives each group's range and the geometric mean of its ratios (the factor its constants would
need to be centred).

    nice .venv/bin/python bench/bench_cost.py [--quick]
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

from bogie.dynamics.executors import SerialExecutor
from bogie.studies import registry
from bogie.studies.options import SPEED_FLOOR

CALIBRATION = Path(__file__).resolve().parent.parent / "calibrations" / "gao2012.json"

SPEEDS = (SPEED_FLOOR, 2.0, 5.0, 10.0, 20.0, 50.0, 80.0, 100.0, 150.0, 200.0, 300.0)
PRESETS = ("reference", "gao2012")
STARTS = (0.001, 0.012)  # yw1(0) [m]: stationary motion, and hunting above the critical speed
WITHIN = 2.0
# The same request measured before each speed, for the load: CPU time is not wall time, but
# a crowded machine (other processes on the cores and their caches) slows it too. Its CPU time
# in the run the constants were calibrated from (22 December 2026, 01:47 UTC, a load of 3 on
# the 2 cores), against which each ratio is also given corrected for the load.
BASELINE = "baseline"
BASELINE_REQUEST = {
    "params": {"preset": "reference"},
    "speed": 150.0,
    "t_end": 20.0,
    "disturbance": {"yw1": 0.012},
    "sample_rate": 0.0,
}
BASELINE_CALIBRATED = 0.042  # [s]

# Per speed: the options each study is measured with (beside speed, preset and disturbance).
INTEGRATORS: dict[str, dict[str, Any]] = {
    "default": {},
    "rtol 1e-6 atol 1e-10": {"rtol": 1e-6, "atol": 1e-10},
    "rtol 1e-10 atol 1e-14": {"rtol": 1e-10, "atol": 1e-14},
    "DOP5": {"method": "DOP5"},
    "DOP5 rtol 1e-6 atol 1e-10": {"method": "DOP5", "rtol": 1e-6, "atol": 1e-10},
    "10 kHz samples": {"sample_rate": 1e4},
}
ANALYSES: dict[str, dict[str, Any]] = {
    "1 kHz": {},
    "20 kHz": {"sample_rate": 2e4},
    "2 exponents every 0.1 s": {"lyapunov": 2, "interval": 0.1},
}
LYAPUNOV: dict[str, dict[str, Any]] = {
    "1 vector, 0.5 s": {"count": 1, "interval": 0.5},
    "6 vectors, 0.05 s": {"count": 6, "interval": 0.05},
    "3 vectors, check": {"count": 3, "check": True},
}
SWEEPS: dict[str, tuple[int, dict[str, Any]]] = {  # workers, options
    "1 chunk": (1, {}),
    "4 chunks, warmup 3": (4, {"warmup": 3}),
}
# A refinement locates the changes of the motion: over the speeds where it changes.
REFINED = {
    "v_start": 60.0,
    "v_end": 130.0,
    "dv": 2.0,
    "transient": 1.0,
    "record": 2.0,
    "direction": "both",
}


class ChunkedSerial(SerialExecutor):
    """Runs a sweep's chunks for ``workers`` one after the other in this process (so their
    CPU time, warm-up included, is this process's)."""

    def __init__(self, workers: int) -> None:
        self.workers = workers


def measure(kind: str, request: dict[str, Any], workers: int = 1) -> tuple[float, float]:
    """Measured CPU seconds and the estimate of one request."""
    study = registry.get(kind)
    options = study.options.model_validate(request)
    began = time.process_time()
    for _ in study.run(options, ChunkedSerial(workers), []):
        pass
    return time.process_time() - began, study.cost(options, workers).cpu_seconds


def verdict(ratio: float) -> str:
    return "ok" if 1 / WITHIN <= ratio <= WITHIN else ("OVER" if ratio > 1 else "under")


class Table:
    """The rows, their ratios as measured and corrected for the load (the baseline's)."""

    def __init__(self) -> None:
        self.ratios: dict[str, list[tuple[float, float]]] = defaultdict(list)
        self.load = 1.0

    def baseline(self) -> None:
        measured, _ = measure("simulate", BASELINE_REQUEST)
        self.load = measured / BASELINE_CALIBRATED
        print(
            f"{BASELINE:34s} {'(reference 150 m/s, 20 s)':34s} {measured:9.3f} s "
            f"{BASELINE_CALIBRATED:9.3f} s {self.load:6.2f} (the load)",
            flush=True,
        )

    def row(self, group: str, what: str, measured: float, estimate: float) -> None:
        ratio, corrected = measured / estimate, measured / estimate / self.load
        self.ratios[group].append((ratio, corrected))
        print(
            f"{group:34s} {what:34s} {measured:9.3f} s {estimate:9.3f} s {ratio:6.2f} "
            f"{verdict(ratio):5s} {corrected:6.2f} {verdict(corrected)}",
            flush=True,
        )

    def summary(self) -> None:
        print(f"\n{'':40s} {'measured / estimate':>27s}   {'corrected for the load':>27s}")
        print(
            f"{'group':34s} {'runs':>5s} {'range':>14s} {'mean':>5s} {'within 2':>8s}   "
            f"{'range':>14s} {'mean':>5s} {'within 2':>8s}"
        )
        groups = {**self.ratios, "all": [r for rows in self.ratios.values() for r in rows]}
        for group, rows in groups.items():
            line = f"{group:34s} {len(rows):5d}"
            for ratios in zip(*rows, strict=True):
                within = sum(1 / WITHIN <= r <= WITHIN for r in ratios)
                mean = math.exp(sum(map(math.log, ratios)) / len(ratios))
                line += (
                    f" {min(ratios):6.2f} to {max(ratios):4.2f} {mean:5.2f} "
                    f"{within:4d}/{len(ratios):<3d}  "
                )
            print(line.rstrip())


def speed_grid(table: Table, speeds: tuple[float, ...]) -> None:
    for preset in PRESETS:
        for speed in speeds:
            table.baseline()
            for start in STARTS:
                seconds = 20.0 if speed >= 5.0 else 4.0
                base: dict[str, Any] = {
                    "params": {"preset": preset},
                    "speed": speed,
                    "disturbance": {"yw1": start},
                }
                what = f"{preset} {speed:g} m/s yw1 {start:g}"
                for name, extra in INTEGRATORS.items():
                    request = {"sample_rate": 0.0, **base, "t_end": seconds, **extra}
                    table.row(f"simulate {name}", what, *measure("simulate", request))
                for name, extra in ANALYSES.items():
                    request = {**base, "transient": seconds / 4, "record": seconds, **extra}
                    table.row(f"analysis {name}", what, *measure("analysis", request))
                for name, extra in LYAPUNOV.items():
                    request = {**base, "transient": seconds / 4, "duration": seconds, **extra}
                    table.row(f"lyapunov {name}", what, *measure("lyapunov", request))
                for name, (workers, extra) in SWEEPS.items():
                    dv = 0.02 * speed
                    request = {
                        "params": {"preset": preset},
                        "v_start": speed,
                        "v_end": speed + 11 * dv,
                        "dv": dv,
                        "transient": seconds / 8,
                        "record": seconds / 4,
                        "disturbance": {"yw1": start},
                        **extra,
                    }
                    table.row(f"sweep {name}", what, *measure("sweep", request, workers))


def refinements(table: Table) -> None:
    table.baseline()
    for preset in PRESETS:
        for width in (0.1, 0.01):
            request = {"params": {"preset": preset}, **REFINED, "refine": width}
            table.row(
                "sweep 60 to 130 m/s, refined",
                f"{preset} to {width:g} m/s",
                *measure("sweep", request),
            )


def branches(table: Table) -> None:
    table.baseline()
    for preset in PRESETS:
        for v_min, v_max, step in ((40.0, 140.0, 1.0), (SPEED_FLOOR, 300.0, 3.0)):
            request = {
                "params": {"preset": preset},
                "v_min": v_min,
                "v_max": v_max,
                "locus_step": step,
            }
            table.row(
                "stationary",
                f"{preset} {v_min:g} to {v_max:g} m/s",
                *measure("stationary", request),
            )
    for preset, v_min, points in (
        ("reference", 40.0, 600),
        ("gao2012", 40.0, 600),
        ("reference", 60.0, 600),
        ("reference", 40.0, 700),
    ):
        request = {"params": {"preset": preset}, "v_min": v_min, "max_points": points}
        table.row(
            "continuation",
            f"{preset} from {v_min:g} m/s, {points} points",
            *measure("continuation", request),
        )
        table.baseline()
    calibration = registry.get("calibration")
    fit: dict[str, Any] = json.loads(CALIBRATION.read_text(encoding="utf-8"))
    needs = {"no branch": ("hopf",), "to C": ("hopf", "fold"), "to D": ("",)}
    for what, prefixes in needs.items():
        targets = [t for t in fit["targets"] if t["quantity"].startswith(prefixes)]
        options = calibration.options.model_validate({**fit, "targets": targets})
        began = time.process_time()
        # The first record: one evaluation, at the base values.
        next(calibration.run(options, SerialExecutor(), []))
        measured = time.process_time() - began
        cost = calibration.cost(options)
        table.row(
            "calibration evaluation", f"targets {what}", measured, cost.cpu_seconds / cost.progress
        )


def main() -> None:
    quick = "--quick" in sys.argv[1:]
    measure("simulate", {"speed": 100.0, "t_end": 0.5})  # the kernels loaded (or compiled)
    measure("lyapunov", {"speed": 100.0, "duration": 0.5, "transient": 0.0})
    table = Table()
    speed_grid(table, SPEEDS[::3] if quick else SPEEDS)
    if not quick:
        refinements(table)
        branches(table)
    table.summary()


if __name__ == "__main__":
    main()
