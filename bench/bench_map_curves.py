"""The continued curves of a critical-speed map: the time of each (the Hopf curve, the curves of
C and of D) on one core with warm kernels, its points, and at 5 values of the parameter its
distance from the grid's point there (the branch followed from the Hopf point).

    .venv/bin/python bench/bench_map_curves.py [--parameter lam] [--start 0.05] [--stop 0.2]
        [--points 100] [--preset gao2012]
"""

from __future__ import annotations

import argparse
import time

from bogie.studies.map import CURVES, MapOptions, hopf_curve, map_point
from bogie.studies.map.special_curves import special_curve

SAMPLES = 5


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="gao2012")
    parser.add_argument("--parameter", default="lam")
    parser.add_argument("--start", type=float, default=0.05)
    parser.add_argument("--stop", type=float, default=0.2)
    parser.add_argument("--points", type=int, default=100)
    args = parser.parse_args()
    options = MapOptions(
        params={"preset": args.preset},
        parameter=args.parameter,
        start=args.start,
        stop=args.stop,
        count=SAMPLES,
        curve_points=args.points,
    )
    params = options.params.build()
    map_point(params, args.parameter, args.start, list(CURVES), 40.0, 140.0)  # (warm kernels)
    print(
        f"{args.preset}: {args.parameter} from {args.start:g} to {args.stop:g}, "
        f"{len(options.curve_values())} values along the curves of C and D"
    )
    curves = {}
    for curve in CURVES:
        began = time.process_time()
        if curve == "hopf":
            records = list(hopf_curve(params, options))
            points = [(r["value"], r["hopf_speed"]) for r in records if r["type"] == "hopf_curve"]
        else:
            records = list(
                special_curve(params, args.parameter, options.curve_values(), curve, 40.0, 140.0)
            )
            points = [(r["value"], r["speed"]) for r in records if r["type"].endswith("_curve")]
        spent = time.process_time() - began
        end = records[-1]
        print(
            f"  {curve}: {len(points)} points in {spent:.1f} s of CPU "
            f"({spent / max(len(points), 1):.2f} s a point); {end['reason']}"
        )
        curves[curve] = dict(points)
    print(f"at the {SAMPLES} grid values, |curve - grid| [m/s]:")
    for value in options.values():
        grid = map_point(params, args.parameter, value, list(CURVES), 40.0, 140.0)
        gaps = []
        for curve, (key, *_) in CURVES.items():
            there = curves[curve].get(value)
            if curve == "hopf":  # (the Hopf curve's own values: the nearest)
                nearest = min(curves[curve], key=lambda v: abs(v - value), default=None)
                there = None if nearest is None or abs(nearest - value) > 1e-12 else there
            if there is None or grid[key] is None:
                gaps.append(f"{curve} -")
            else:
                gaps.append(f"{curve} {abs(there - grid[key]):.1e}")
        print(f"  {args.parameter} = {value:.6g}: " + ", ".join(gaps))


if __name__ == "__main__":
    main()
