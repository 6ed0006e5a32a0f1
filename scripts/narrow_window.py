"""Narrow the window of stable asymmetric cycles above D (V_E - V_D) along the parameter
directions the nine published numbers leave unidentified, which keep them to first order:
from a base (a calibration document or record log, as ``map_unidentified.py --base``), each
round estimates the window's gradient along every unidentified combination by central
differences (``--h`` in ln p), steps against it (a line search over ``--lengths``), and takes
the narrowest window whose V_A, V_C and V_D stay within ``--tolerance`` times their published
tolerances; ``--rounds`` rounds.

    .venv/bin/python scripts/narrow_window.py --workers 2 \\
        --base calibrations/logs/gao2012-subcritical-d-weighted.jsonl

Every point is stored in ``.cache/narrow-window-NAME.jsonl`` as it is made (a rerun takes
them); writes its report in docs/validation (``narrow-window-NAME``) and the narrowest bogie
as a parameter set (``bogie ... --params FILE``, the editor's import) in
``calibrations/NAME-window-narrowed.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from contextlib import closing
from pathlib import Path
from typing import Any

import numpy as np

from bogie.dynamics.executors import ProcessExecutor, SerialExecutor, Task
from bogie.model.params import PARAMETER_NAMES

sys.path.insert(0, str(Path(__file__).resolve().parent))
from map_unidentified import _point, base_of, shifted

ROOT = Path(__file__).resolve().parent.parent
COMMAND = "python scripts/narrow_window.py --workers 2"
# The published V_A, V_C, V_D and their tolerances (docs/model.md section 9), as the fit of
# gao2012 asks for them: value and 1 / weight.
PUBLISHED = {
    t["quantity"]: (t["value"], 1.0 / t["weight"])
    for t in json.loads((ROOT / "calibrations" / "gao2012.json").read_text())["targets"]
    if t["quantity"] in ("hopf_speed", "fold_speed", "branch_point_speed")
}


def shift_key(shift: np.ndarray) -> str:
    return ",".join(f"{d:.6f}" for d in shift)


def misses(row: dict[str, Any]) -> float:
    """The largest miss of V_A, V_C, V_D in units of their tolerances (inf: not computed)."""
    if any(row.get(k) is None for k in PUBLISHED):
        return math.inf
    return max(abs(row[k] / v - 1) / tol for k, (v, tol) in PUBLISHED.items())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--base", type=Path, required=True)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--h", type=float, default=0.02)
    parser.add_argument("--lengths", type=float, nargs="+", default=[0.02, 0.05, 0.1, 0.2])
    parser.add_argument("--tolerance", type=float, default=1.0)
    args = parser.parse_args()
    name, base, combos = base_of(args.base)
    names = [n for n in PARAMETER_NAMES if n != "spin_preload"]
    vectors = np.array([[c["combination"].get(n, 0.0) for n in names] for c in combos])
    cache = ROOT / ".cache" / f"narrow-window-{name}.jsonl"
    stored = [json.loads(line) for line in cache.read_text().splitlines()] if cache.exists() else []
    known = {r["key"]: r for r in stored}
    made: set[str] = set()  # (this run's points, whether stored before or not)
    executor = ProcessExecutor(args.workers) if args.workers > 1 else SerialExecutor()

    def evaluate(labelled: list[tuple[str, np.ndarray]]) -> list[dict[str, Any]]:
        # (stored by the shift itself: a rerun with other lengths moves the later rounds)
        points = [(shift_key(shift), shift) for _, shift in labelled]
        made.update(key for key, _ in points)
        todo = [(key, shift) for key, shift in dict(points).items() if key not in known]
        tasks = [
            Task(_point, (i, 0.0, shifted(base, dict(zip(names, s, strict=True))), None))
            for i, (_, s) in enumerate(todo)
        ]
        with cache.open("a") as out:
            for _, row in executor.stream(tasks):
                key, shift = todo[row["direction"]]
                row.update(key=key, shift=dict(zip(names, shift.tolist(), strict=True)))
                known[key] = row
                out.write(json.dumps(row) + "\n")
                out.flush()
                print(row.get("asymmetric_window"), f"{misses(row):.2f}", flush=True)
        return [known[key] for key, _ in points]

    centre = np.zeros(len(names))
    rounds: list[dict[str, Any]] = []
    cache.parent.mkdir(exist_ok=True)
    with closing(executor):
        (start,) = evaluate([("round0", centre)])
        best = start
        for r in range(1, args.rounds + 1):
            probes = [
                (f"round{r}-d{k}{sign}", centre + (args.h if sign == "+" else -args.h) * v)
                for k, v in enumerate(vectors)
                for sign in "+-"
            ]
            rows = evaluate(probes)
            gradient = np.zeros(len(vectors))
            for k in range(len(vectors)):
                up, down = (
                    rows[2 * k].get("asymmetric_window"),
                    rows[2 * k + 1].get("asymmetric_window"),
                )
                if up is not None and down is not None:
                    gradient[k] = (up - down) / (2 * args.h)
            size = float(np.linalg.norm(gradient))
            if size == 0:
                break
            direction = -(gradient / size) @ vectors  # (unit in the combinations' space)
            line = evaluate(
                [(f"round{r}-l{length:g}", centre + length * direction) for length in args.lengths]
            )
            # (the probes too: where the window is not smooth, one of them may beat the line)
            moves = [length * direction for length in args.lengths] + [
                shift - centre for _, shift in probes
            ]
            candidates = [
                (row, move)
                for row, move in zip(line + rows, moves, strict=True)
                if row.get("asymmetric_window") is not None and misses(row) <= args.tolerance
            ]
            found = min(candidates, key=lambda c: c[0]["asymmetric_window"], default=None)
            rounds.append(
                {
                    "round": r,
                    "gradient_norm": size,
                    "line": [
                        (length, row.get("asymmetric_window"), misses(row))
                        for row, length in zip(line, args.lengths, strict=True)
                    ],
                    "taken": None if found is None else taken(found[1], direction, args),
                    "window": best["asymmetric_window"]
                    if found is None
                    else found[0]["asymmetric_window"],
                }
            )
            if found is None or found[0]["asymmetric_window"] >= best["asymmetric_window"]:
                break
            best = found[0]
            centre = centre + found[1]
    # (the narrowest of every point this run made, a gradient's probes among them)
    best = min(
        (
            known[key]
            for key in made
            if known[key].get("asymmetric_window") is not None
            and misses(known[key]) <= args.tolerance
        ),
        key=lambda r: r["asymmetric_window"],
    )
    written = ROOT / f"docs/validation/narrow-window-{name}.md"
    written.write_text(report(name, args, start, best, rounds, names))
    narrowest = shifted(base, best.get("shift", {}))
    command = f"{COMMAND} --base {args.base} " + " ".join(
        f"--{k} {' '.join(map(str, v)) if isinstance(v, list) else v}"
        for k, v in (("h", args.h), ("rounds", args.rounds), ("lengths", args.lengths))
    )
    parameter_set = {
        "name": "gao2012",
        "description": f"the narrowest asymmetric window above D ({best['asymmetric_window']:.3f} "
        f"m/s) found from {name} along the directions its nine numbers leave unidentified, by "
        f"{command}",
        "values": narrowest.model_dump(),
    }
    candidate = ROOT / "calibrations" / f"{name}-window-narrowed.json"
    candidate.write_text(json.dumps(parameter_set, indent=2) + "\n")


def taken(move: np.ndarray, direction: np.ndarray, args: argparse.Namespace) -> str:
    """The step a round took: a length of the line search, or a gradient's probe."""
    for length in args.lengths:
        if np.allclose(move, length * direction):
            return f"{length:g} along the line"
    return f"a probe ({args.h:g} along one combination)"


def report(
    name: str,
    args: argparse.Namespace,
    start: dict[str, Any],
    best: dict[str, Any],
    rounds: list[dict[str, Any]],
    names: list[str],
) -> str:
    command = f"{COMMAND} --base {args.base} --rounds {args.rounds}"

    def row(point: dict[str, Any], what: str) -> str:
        keys = ("hopf_speed", "fold_speed", "branch_point_speed", "branch_point_curvature")
        values = " | ".join(f"{point.get(k, math.nan):.4f}" for k in keys)
        return (
            f"| {what} | {values} | {point.get('asymmetric_end_speed', math.nan):.4f} | "
            f"{point.get('asymmetric_window', math.nan):.3f} | {misses(point):.2f} |"
        )

    lines = [
        "# Narrowing the asymmetric window above D along the unidentified directions",
        "",
        f"Made by `{command}` from `{name}`: each round the window's gradient along each of",
        "the combinations the nine numbers leave unidentified (central differences of "
        f"{args.h:g} in ln p), then a line search against it over {args.lengths} (in ln p),",
        f"keeping V_A, V_C, V_D within {args.tolerance:g} times their published tolerances.",
        "",
        "| point | V_A | V_C | V_D | curvature [1/mm^2] | V_E | window [m/s] | largest miss "
        "(of its tolerance) |",
        "|---|---|---|---|---|---|---|---|",
        row(start, "start"),
        row(best, "narrowest"),
        "",
        "| round | gradient norm [m/s per ln p] | line search (length, window, miss) | taken |",
        "|---|---|---|---|",
    ]
    for entry in rounds:
        line = "; ".join(
            f"{length:g}: {'-' if w is None else f'{w:.3f}'}, {m:.2f}"
            for length, w, m in entry["line"]
        )
        lines.append(
            f"| {entry['round']} | {entry['gradient_norm']:.2f} | {line} | {entry['taken']} |"
        )
    shift = best.get("shift", {})
    moved = sorted(((n, d) for n, d in shift.items() if abs(d) > 1e-4), key=lambda x: -abs(x[1]))
    lines += [
        "",
        "The narrowest point's largest changes (in ln p): "
        + (", ".join(f"{n} {d:+.3f}" for n, d in moved[:8]) or "none")
        + ".",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
