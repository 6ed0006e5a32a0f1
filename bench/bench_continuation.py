"""Time to locate the Hopf point of the bogie's stationary solution (goal under 1 s) and to
trace the periodic branch from it (goal: 200 points under 60 s) (issue 5).

Baselines measured in the same run: one eigenvalue computation of the Jacobian at the zero
solution (the location costs a 60-point scan and Brent's method to 1e-9 m/s), and one
integration of the variational equations over a period (what a Newton iteration costs).

    .venv/bin/python bench/bench_continuation.py
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

import bogie
from bogie.dynamics.periodic import OrbitPoint, OrbitSettings, _Problem
from bogie.errors import ConvergenceError
from bogie.studies.continuation import periodic_branch_from_hopf
from bogie.studies.stationary import hopf_point

PARAMS = bogie.presets.get("reference")


def best(function: Callable[[], object], repeats: int = 5) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return min(times)


def main() -> None:
    hopf = hopf_point(PARAMS)  # warm up
    locate = best(lambda: hopf_point(PARAMS))
    one = best(lambda: np.linalg.eigvals(bogie.jacobian(np.zeros(14), 90.0, PARAMS)), 50)
    print(f"Hopf point V = {hopf.value:.9f} m/s, {hopf.frequency:.6f} rad/s, located in "
          f"{locate * 1e3:.1f} ms = {locate / one:.0f} eigenvalue computations of "
          f"{one * 1e6:.0f} us each")  # fmt: skip

    started = time.perf_counter()
    points: list[OrbitPoint] = []
    stopped = ""
    try:
        for point in periodic_branch_from_hopf(PARAMS, hopf=hopf):
            points.append(point)
            if len(points) == 200:
                break
    except ConvergenceError as exc:
        stopped = f"; stopped: {exc}"
    branch = time.perf_counter() - started
    problem = _Problem(bogie.BOGIE, PARAMS.to_vector(1.0), 0, OrbitSettings(rtol=1e-9, atol=1e-12))
    last = points[-1]
    monodromy = best(lambda: problem.flow_with_monodromy(last.state, last.period, last.value), 3)
    per_point = branch / len(points)
    print(f"periodic branch: {len(points)} points in {branch:.1f} s ({per_point:.3f} s per point "
          f"= {per_point / monodromy:.1f} monodromy integrations of {monodromy * 1e3:.0f} ms), "
          f"{points[0].value:.3f} -> {last.value:.3f} m/s{stopped}")  # fmt: skip


if __name__ == "__main__":
    main()
