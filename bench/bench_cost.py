"""The service's CPU cost model (``bogie.studies.registry.cpu_seconds_per_second``) against
measured CPU time, from the speed floor to 300 m/s (issue 13): the estimate should be within a
factor 2 of the measurement. For each speed, both presets, from a small and a large
disturbance (stationary and hunting motion), the CPU time of ``bogie simulate`` over a few
simulated seconds, its estimate, and their ratio; the last line the range of the ratios.

    .venv/bin/python bench/bench_cost.py
"""

from __future__ import annotations

import time

import bogie
from bogie.studies.options import SPEED_FLOOR
from bogie.studies.registry import cpu_seconds_per_second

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


if __name__ == "__main__":
    main()
