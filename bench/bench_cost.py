"""The service's CPU cost model (``bogie.studies.registry.cpu_seconds_per_second``) against
measured CPU time, from the speed floor to 300 m/s (issue 13): the estimate should be within a
factor 2 of the measurement. For each speed, both presets, from a small and a large
disturbance (stationary and hunting motion), the CPU time of ``bogie simulate`` over a few
simulated seconds, its estimate, and their ratio; the last line the range of the ratios.
Then the continuation's model (its default request on both presets, and from 60 m/s) and the
calibration's (one evaluation, for targets that need no branch, the fold C, and D), each
against the CPU time of the same request.

    .venv/bin/python bench/bench_cost.py
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import bogie
from bogie.dynamics.executors import SerialExecutor
from bogie.studies import registry
from bogie.studies.options import SPEED_FLOOR
from bogie.studies.registry import cpu_seconds_per_second

CALIBRATION = Path(__file__).resolve().parent.parent / "calibrations" / "gao2012.json"

SPEEDS = (SPEED_FLOOR, 2.0, 5.0, 10.0, 20.0, 50.0, 80.0, 100.0, 150.0, 200.0, 300.0)


def main() -> None:
    bogie.simulate(bogie.presets.get("reference"), 100.0, bogie.state(yw1=0.012), 0.5)  # compile
    ratios = []
    print(f"{'preset':>9s} {'V [m/s]':>8s} {'yw1(0)':>7s} {'measured':>12s} {'estimate':>12s} "
          f"{'ratio':>6s}")  # fmt: skip
    for preset in ("reference", "gao2012"):
        params = bogie.presets.get(preset)
        for speed in SPEEDS:
            for start in (0.001, 0.012):
                seconds = 2.0 if speed >= 5.0 else 0.5
                began = time.process_time()
                bogie.simulate(params, speed, bogie.state(yw1=start), seconds, sample_rate=None)
                measured = (time.process_time() - began) / seconds
                estimate = cpu_seconds_per_second(speed)
                ratios.append(estimate / measured)
                print(f"{preset:>9s} {speed:8g} {start:7.3f} {measured * 1e3:9.2f} ms "
                      f"{estimate * 1e3:9.2f} ms {estimate / measured:6.2f}")  # fmt: skip
    print(f"estimate / measured over {len(ratios)} runs: {min(ratios):.2f} to {max(ratios):.2f}"
          " (goal: within 0.5 to 2)")  # fmt: skip
    more = continuation_and_calibration()
    print(f"continuation and calibration, estimate / measured: {min(more):.2f} to "
          f"{max(more):.2f} (goal: within 0.5 to 2)")  # fmt: skip


def continuation_and_calibration() -> list[float]:
    """Estimate / measured of whole continuations and of one calibration evaluation."""
    ratios = []
    continuation = registry.get("continuation")
    for preset, v_min in (("reference", 40.0), ("gao2012", 40.0), ("reference", 60.0)):
        options = continuation.options.model_validate({"params": {"preset": preset},
                                                       "v_min": v_min})  # fmt: skip
        began = time.process_time()
        orbits = sum(r["type"] == "orbit" for r in continuation.run(options, SerialExecutor(), []))
        measured = time.process_time() - began
        estimate = continuation.cost(options).cpu_seconds
        ratios.append(estimate / measured)
        print(f"continuation {preset:>9s} from {v_min:g} m/s ({orbits} cycles): measured "
              f"{measured:7.2f} s, estimate {estimate:7.2f} s, ratio {ratios[-1]:.2f}")  # fmt: skip
    calibration = registry.get("calibration")
    request: dict[str, Any] = json.loads(CALIBRATION.read_text(encoding="utf-8"))
    needs = {"no branch": ("hopf",), "to C": ("hopf", "fold"), "to D": ("",)}
    for what, prefixes in needs.items():
        targets = [t for t in request["targets"] if t["quantity"].startswith(prefixes)]
        options = calibration.options.model_validate({**request, "targets": targets})
        began = time.process_time()
        # The first record: one evaluation, at the base values.
        next(calibration.run(options, SerialExecutor(), []))
        measured = time.process_time() - began
        cost = calibration.cost(options)
        estimate = cost.cpu_seconds / cost.progress
        ratios.append(estimate / measured)
        print(f"calibration evaluation, targets {what:9s}: measured {measured:7.2f} s, "
              f"estimate {estimate:7.2f} s, ratio {ratios[-1]:.2f}")  # fmt: skip
    return ratios


if __name__ == "__main__":
    main()
