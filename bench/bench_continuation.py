"""The continuation of the reference bogie's hunting cycles from the Hopf point: the current
method (half-period map for the symmetric cycles, analytic variational equations, chord
corrector) against the baseline it replaced (full period, complex-step variational equations,
a fresh Jacobian at every Newton iteration: ``branch_settings(baseline=True)``), measured in the
same run (the aim: a 200-point branch in at most 1/5 of the baseline's time).

Printed: the Hopf point's location time; per method the time for 200 points, the speed they
reach and the time per point; the time to follow the whole symmetric branch to 130 m/s (A, the
folds, the grazing points, C and D); the cost of one monodromy matrix of each kind.

    .venv/bin/python bench/bench_continuation.py
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

import bogie
from bogie.dynamics.orbits import OrbitPoint
from bogie.dynamics.shooting import Shooting
from bogie.errors import ConvergenceError
from bogie.model.system import BOGIE
from bogie.studies.continuation import (
    BASELINE_SYSTEM,
    ContinuationOptions,
    branch_settings,
    periodic_branch_from_hopf,
)
from bogie.studies.stationary import StationaryOptions, hopf_point

PARAMS = bogie.presets.get("reference")
POINTS = 200


def best(function: Callable[[], object], repeats: int = 5) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return min(times)


def branch(baseline: bool, points: int, v_max: float = 140.0) -> tuple[float, list[OrbitPoint]]:
    options = ContinuationOptions(v_max=v_max, max_points=points)
    settings = branch_settings(options, baseline=baseline)
    system = BASELINE_SYSTEM if baseline else BOGIE
    found: list[OrbitPoint] = []
    started = time.perf_counter()
    try:
        for point in periodic_branch_from_hopf(PARAMS, options, settings=settings, system=system):
            found.append(point)
    except ConvergenceError as exc:
        print(f"  (stopped: {exc})")
    return time.perf_counter() - started, found


def main() -> None:
    speeds = StationaryOptions()  # the stationary study's, 40 to 140 m/s
    hopf = hopf_point(PARAMS, speeds)  # warm up
    locate = best(lambda: hopf_point(PARAMS, speeds))
    print(f"Hopf point V = {hopf.value:.9f} m/s, located in {locate * 1e3:.1f} ms")
    branch(False, 5)  # compile and warm up both
    branch(True, 5)

    times = {}
    for name, baseline in (("baseline", True), ("current", False)):
        elapsed, points = branch(baseline, POINTS)
        times[name] = elapsed
        specials = ", ".join(f"{p.special.kind} {p.value:.4f}" for p in points if p.special)
        per_point = elapsed / len(points) * 1e3
        print(
            f"{name:8s}: {len(points)} points in {elapsed:6.2f} s ({per_point:.1f} ms per "
            f"point), {points[0].value:.3f} -> {points[-1].value:.3f} m/s, special points: "
            f"{specials}"
        )
    print(
        f"ratio current / baseline, {POINTS} points: {times['current'] / times['baseline']:.3f} "
        f"({times['baseline'] / times['current']:.1f} times faster)"
    )

    elapsed, points = branch(False, 2000, v_max=130.0)
    print(
        f"current, the whole symmetric branch to 130 m/s: {len(points)} points in "
        f"{elapsed:.2f} s; special points: "
        + ", ".join(f"{p.special.kind} {p.value:.6f}" for p in points if p.special)
    )

    last = points[len(points) // 2]
    z = np.concatenate([last.state, [last.period, last.value]])
    scale = np.ones(16)
    half = Shooting(BOGIE, PARAMS.to_vector(1.0), 0, True, scale)
    full = Shooting(BASELINE_SYSTEM, PARAMS.to_vector(1.0), 0, False, scale)
    t_half = best(lambda: half.map_with_derivative(z[:14], z[14], z[15]), 5)
    t_full = best(lambda: full.map_with_derivative(z[:14], z[14], z[15]), 5)
    print(
        f"one monodromy matrix at {last.value:.2f} m/s: half period, analytic "
        f"{t_half * 1e3:.2f} ms; full period, complex step {t_full * 1e3:.2f} ms "
        f"(ratio {t_half / t_full:.3f})"
    )


if __name__ == "__main__":
    main()
