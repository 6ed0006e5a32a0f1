"""Time to locate the Hopf point of the bogie's stationary solution (issue 5; goal under 1 s).

The baseline measured in the same run is one eigenvalue computation of the Jacobian at the
zero solution; the location costs a 60-point scan and Brent's method (to 1e-9 m/s).

    .venv/bin/python bench/bench_continuation.py
"""

from __future__ import annotations

import time

import numpy as np

import bogie
from bogie.studies.stationary import hopf_point

PARAMS = bogie.presets.get("reference")


def best(function: object, repeats: int = 5) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()  # type: ignore[operator]
        times.append(time.perf_counter() - started)
    return min(times)


def main() -> None:
    hopf = hopf_point(PARAMS)  # warm up
    locate = best(lambda: hopf_point(PARAMS))
    one = best(lambda: np.linalg.eigvals(bogie.jacobian(np.zeros(14), 90.0, PARAMS)), 50)
    print(
        f"Hopf point V = {hopf.value:.9f} m/s, {hopf.frequency:.6f} rad/s, located in "
        f"{locate * 1e3:.1f} ms = {locate / one:.0f} eigenvalue computations of "
        f"{one * 1e6:.0f} us each"
    )


if __name__ == "__main__":
    main()
