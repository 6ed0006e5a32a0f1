"""Integrator throughput on a reference case, against baselines measured in the same run.

The case: preset ``reference``, V = 100 m/s, from yw1 = 12 mm (all else zero), 10 s,
rtol = 1e-8, atol = 1e-12. Prints simulated seconds per wall-clock second for

- bogie-lab DOP5 and DOP853 (Sigma1/Sigma2 crossings located, no sampled output; and with
  1 kHz sampled output),
- scipy ``solve_ivp(method="DOP853")`` on the model written as a Python function
  (``bogie.model.reference.reference_rhs``),
- numbalsoda's DOP853 on the same compiled right-hand side, when numbalsoda is installed
  (``pip install -e '.[bench]'``; it builds with a Fortran compiler: ``apt-get install gfortran``),

then the ratios, the effect of locating the flange kinks, and the JIT compile time of a cold
start and the start-up time of a warm (cached) process.

    .venv/bin/python bench/bench_integrator.py [--repeats N] [--skip-scipy]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

import bogie
from bogie.model.reference import reference_rhs
from bogie.studies.simulate import SECTIONS

V = 100.0
T_END = 10.0
RTOL = 1e-8
ATOL = 1e-12
PARAMS = bogie.presets.get("reference")
Y0 = bogie.state(yw1=0.012)


def best_time(run: Callable[[], object], repeats: int) -> float:
    """Best of ``repeats`` wall-clock times (the machine is noisy; the minimum is the signal)."""
    return best_times({"run": run}, repeats)["run"]


def best_times(runs: dict[str, Callable[[], object]], repeats: int) -> dict[str, float]:
    """Best wall-clock time of each run, the runs interleaved round-robin so that a slow spell
    of this shared machine hits all contenders alike."""
    best = dict.fromkeys(runs, float("inf"))
    for _ in range(repeats):
        for name, run in runs.items():
            started = time.perf_counter()
            run()
            best[name] = min(best[name], time.perf_counter() - started)
    return best


def ours(
    method: str, rtol: float = RTOL, **options: object
) -> Callable[[], bogie.SimulationResult]:
    def run() -> bogie.SimulationResult:
        result = bogie.simulate(
            PARAMS, V, Y0, T_END, method=method, rtol=rtol, atol=ATOL, **options
        )  # type: ignore[arg-type]
        assert result.success, result.message
        return result

    return run


def scipy_dop853() -> object:
    from scipy.integrate import solve_ivp

    result = solve_ivp(
        lambda t, y: reference_rhs(y, V, PARAMS),
        (0.0, T_END),
        Y0,
        method="DOP853",
        rtol=RTOL,
        atol=ATOL,
    )
    assert result.success
    return result


def numbalsoda_runner(rtol: float = RTOL) -> Callable[[], NDArray[np.float64]] | None:
    try:
        import numbalsoda
    except ImportError:
        return None
    from numba import carray, cfunc

    from bogie.model.equations import bogie_rhs_generic

    @cfunc(numbalsoda.lsoda_sig)
    def rhs(t, u, du, p):  # type: ignore[no-untyped-def]
        bogie_rhs_generic(carray(u, (14,)), carray(p, (38,)), carray(du, (14,)))

    address = rhs.address
    data = PARAMS.to_vector(V)
    t_eval = np.array([0.0, T_END])

    def run() -> NDArray[np.float64]:
        usol, success = numbalsoda.dop853(
            address, Y0.copy(), t_eval, data=data, rtol=rtol, atol=ATOL, mxstep=10_000_000
        )
        assert success
        return np.asarray(usol[-1])

    return run


def process_time(code: str, cache_dir: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], env=env, check=True)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--skip-scipy", action="store_true")
    args = parser.parse_args()

    print(
        f"case: reference preset, V = {V} m/s, yw1(0) = 12 mm, {T_END} s, "
        f"rtol = {RTOL:g}, atol = {ATOL:g}; best of {args.repeats}"
    )
    runs: dict[str, Callable[[], object]] = {
        "bogie-lab DOP5": ours("DOP5", sample_rate=0),
        "bogie-lab DOP853": ours("DOP853", sample_rate=0),
        "bogie-lab DOP5 + 1 kHz samples": ours("DOP5", sample_rate=1000.0),
        "bogie-lab DOP853 + 1 kHz samples": ours("DOP853", sample_rate=1000.0),
    }
    nbl = numbalsoda_runner()
    if nbl is not None:
        runs["numbalsoda DOP853 (same compiled rhs)"] = nbl
    for run in runs.values():
        run()  # compile / warm up
    rates = {name: T_END / seconds for name, seconds in best_times(runs, args.repeats).items()}
    if not args.skip_scipy:
        rates["scipy solve_ivp DOP853 (Python rhs)"] = T_END / best_time(scipy_dop853, 1)
    width = max(map(len, rates)) + 2
    for name, rate in rates.items():
        print(f"  {name:<{width}} {rate:10.2f} simulated s per s")
    if nbl is None:
        print("  numbalsoda: not installed (pip install -e '.[bench]', needs gfortran)")

    print("ratios:")
    for ours_name in ("bogie-lab DOP5", "bogie-lab DOP853"):
        for base in (
            "scipy solve_ivp DOP853 (Python rhs)",
            "numbalsoda DOP853 (same compiled rhs)",
        ):
            if base in rates:
                print(f"  {ours_name} / {base}: {rates[ours_name] / rates[base]:.2f}")

    print("flange kinks (located vs not), error of y(10 s) against rtol = 1e-13:")
    # (by the engine: the reference is tighter than a study's tolerances go, atol >= 1e-14)
    exact = bogie.dynamics.integrate(
        bogie.BOGIE, PARAMS.to_vector(V), Y0, T_END, rtol=1e-13, atol=1e-16, section=SECTIONS
    )
    scale = np.abs(exact.y_final).max()
    for method in ("DOP5", "DOP853"):
        for locate in (True, False):
            run = ours(method, sample_rate=0, locate_switches=locate)
            result = run()
            rate = T_END / best_time(run, args.repeats)
            error = np.abs(result.y_final - exact.y_final).max() / scale
            s = result.stats
            print(
                f"  {method:7s} located={locate!s:5s}: steps {s.steps:6d}, rejected "
                f"{s.rejected_steps:5d}, rhs evaluations {s.rhs_evaluations:7d}, "
                f"relative error {error:.2e}, {rate:7.1f} simulated s per s"
            )

    print("work-precision (relative error of y(10 s) against rtol = 1e-13 @ simulated s per s):")
    for rtol in (1e-7, 1e-8, 1e-9, 1e-10):
        with_rtol: dict[str, Callable[[], object]] = {
            method: ours(method, rtol, sample_rate=0) for method in ("DOP5", "DOP853")
        }
        nbl_rtol = numbalsoda_runner(rtol)
        if nbl_rtol is not None:
            with_rtol["numbalsoda"] = nbl_rtol
        finals = {name: run() for name, run in with_rtol.items()}
        seconds = best_times(with_rtol, max(3, args.repeats // 3))
        cells = []
        for name, final in finals.items():
            y_final = final.y_final if isinstance(final, bogie.SimulationResult) else final
            error = np.abs(np.asarray(y_final) - exact.y_final).max() / scale
            cells.append(f"{name} {error:.1e} @ {T_END / seconds[name]:3.0f}")
        print(f"  rtol {rtol:g}: " + " | ".join(cells))

    code = (
        "import bogie; bogie.simulate(bogie.presets.get('reference'), 100.0, "
        "bogie.state(yw1=0.012), 0.1)"
    )
    with tempfile.TemporaryDirectory() as cache:
        cold = process_time(code, cache)
        warm = min(process_time(code, cache) for _ in range(3))
        bare = min(process_time("import numba, scipy, pydantic", cache) for _ in range(3))
    print(f"cold start (empty numba cache: JIT compile + run): {cold:.2f} s")
    print(
        f"warm start (cached machine code, new process): {warm:.2f} s "
        f"(of which importing numba, scipy, pydantic: {bare:.2f} s)"
    )


if __name__ == "__main__":
    main()
