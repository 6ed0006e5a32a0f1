"""Time for the 3 largest Lyapunov exponents of the bogie over 200 s of simulated time.

Reference preset at 100 m/s (a hunting cycle) and 129 m/s (irregular motion), from a 12 mm
disturbance settled for 20 s; Benettin QR every 0.5 s, DOP853 at rtol 1e-8. The baseline in the
same run: the same 200 s of the plain state integration (no tangent vectors). Goal: under 20 s.

    .venv/bin/python bench/bench_lyapunov.py
"""

from __future__ import annotations

import time

import bogie
from bogie.dynamics.lyapunov import lyapunov_spectrum

PARAMS = bogie.presets.get("reference")
DURATION = 200.0


def main() -> None:
    lyapunov_spectrum(
        bogie.BOGIE, PARAMS.to_vector(100.0), bogie.state(yw1=0.012), count=3, duration=1.0
    )  # compile / load the cache
    for speed in (100.0, 129.0):
        y0 = bogie.simulate(PARAMS, speed, bogie.state(yw1=0.012), 20.0, sample_rate=0)
        started = time.perf_counter()
        result = lyapunov_spectrum(
            bogie.BOGIE,
            PARAMS.to_vector(speed),
            y0.y_final,
            count=3,
            duration=DURATION,
            interval=0.5,
        )
        seconds = time.perf_counter() - started
        started = time.perf_counter()
        bogie.simulate(PARAMS, speed, y0.y_final, DURATION, sample_rate=0)
        plain = time.perf_counter() - started
        exponents = ", ".join(
            f"{value:+.4f} ± {error:.4f}"
            for value, error in zip(result.exponents, result.error, strict=True)
        )
        print(
            f"V = {speed:g} m/s: 3 exponents over {DURATION:g} s in {seconds:.2f} s "
            f"({seconds / plain:.1f} x the plain integration, {plain:.2f} s): {exponents} 1/s"
        )


if __name__ == "__main__":
    main()
