"""What the motion just above D does along the parameter directions the nine published numbers
leave unidentified: from the ``gao2012`` preset, each combination its fit reports as not
identified (``fit.unidentified``: unit vectors in d ln(parameter), singular value at most
1e-3 of the largest, so the nine numbers stay put to first order) is stepped by ``--steps``
in ln(parameter); at each point the nine numbers' quantities, the curvature of D (its
criticality), the attractor an up path (from 124 m/s, or ``--path-start``) reaches at 125.5
and 127 m/s, the attractor the down path from 127 m/s reaches at 124.5 m/s and where it turns
symmetric (the end of a hysteresis, if any).

    .venv/bin/python scripts/map_unidentified.py --workers 2

Every point is stored in ``.cache/unidentified-map.jsonl`` as it is made (a rerun takes them);
writes ``docs/validation/unidentified-map.md``. ``--window``: the window of stable asymmetric
cycles above D (V_E - V_D, from the continuation) at each point instead of the motion (some
12 s a point). ``--base FILE``: from a calibration
document instead (``bogie calibrate --out``, or the record log of ``--resume``, which ends
with it: its fitted parameters and its unidentified combinations), stored and written under
the file's name (``unidentified-map-NAME``).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Iterator
from contextlib import closing
from pathlib import Path
from typing import Any

from bogie.dynamics.executors import ProcessExecutor, SerialExecutor, Task
from bogie.errors import BogieError
from bogie.model import presets
from bogie.model.params import BogieParams
from bogie.studies.calibrate import Target, model_quantities, motion_quantities

ROOT = Path(__file__).resolve().parent.parent
COMMAND = "python scripts/map_unidentified.py --workers 2"
STATIC = (
    "hopf_speed",
    "hopf_frequency",
    "fold_speed",
    "branch_point_speed",
    "branch_point_criticality",
)
WINDOW = ("asymmetric_window",)  # (with --window: V_E - V_D, instead of the motion)


def motion(path_start: float) -> tuple[Target, ...]:
    """The motion targets computed at each point: the up path from ``path_start`` at 125.5
    and 127 m/s, the down path from 127 m/s at 124.5 m/s, and where that turns symmetric."""
    up = {"start": path_start, "dv": 0.5}
    return (
        Target("attractor", "stationary", speed=125.5, protocol=up),
        Target("attractor", "stationary", speed=127.0, protocol=up),
        Target("attractor", "stationary", speed=124.5, protocol={"start": 127.0, "dv": 0.5}),
        Target("hysteresis_end", 120.0, speed=127.0, protocol={"dv": 0.25, "width": 0.01}),
    )


def base_of(document: Path | None) -> tuple[str, BogieParams, list[dict[str, Any]]]:
    """The map's name, its base parameters and the combinations its fit leaves unidentified:
    the gao2012 preset's, or a calibration document's."""
    if document is None:
        fit = presets.describe("gao2012").fit
        assert fit is not None
        return "gao2012", presets.get("gao2012"), list(fit["unidentified"])
    text = document.read_text()
    # (a record log of bogie calibrate --resume ends with the calibration document)
    data = json.loads(text.splitlines()[-1] if document.suffix == ".jsonl" else text)
    return document.stem, BogieParams.model_validate(data["params"]), list(data["unidentified"])


def shifted(base: BogieParams, shift: dict[str, float]) -> BogieParams:
    """``base`` with each named parameter moved by its shift in ln p."""
    return base.replace(**{n: getattr(base, n) * math.exp(d) for n, d in shift.items() if d})


def stepped(base: BogieParams, combination: dict[str, float], step: float) -> BogieParams:
    return shifted(base, {name: step * c for name, c in combination.items()})


def _point(
    direction: int, step: float, params: BogieParams, path_start: float | None
) -> Iterator[dict[str, Any]]:
    """In a worker: one point of the map (the failure's reason where the model has none);
    ``path_start`` None: the window of asymmetric cycles above D instead of the motion."""
    found: dict[str, Any] = {"direction": direction, "step": step}
    started = time.process_time()
    try:
        found.update(model_quantities(params, STATIC + (WINDOW if path_start is None else ())))
    except BogieError as exc:
        found["failure"] = str(exc)
    try:
        if path_start is not None:
            found.update(motion_quantities(params, motion(path_start), v_min=110.0))
    except BogieError as exc:
        found["motion_failure"] = str(exc)
    found["cpu_s"] = time.process_time() - started
    yield found


def points(
    base: BogieParams, combos: list[dict[str, Any]], steps: list[float]
) -> list[tuple[int, float, BogieParams]]:
    made = [(-1, 0.0, base)]
    for k, entry in enumerate(combos):
        made += [(k, s, stepped(base, entry["combination"], s)) for s in steps]
    return made


def direction_name(k: int, combos: list[dict[str, Any]]) -> str:
    """A direction by its three largest components (the base point: "base")."""
    if k < 0:
        return "base"
    largest = sorted(combos[k]["combination"].items(), key=lambda item: -abs(item[1]))[:3]
    return f"{k}: " + ", ".join(f"{n} {c:+.2f}" for n, c in largest)


def number(row: dict[str, Any], key: str, digits: int = 3) -> str:
    value = row.get(key)
    return "-" if value is None else f"{value:.{digits}f}"


def window_report(
    rows: list[dict[str, Any]], combos: list[dict[str, Any]], name: str, command: str
) -> str:
    """The map of the asymmetric window above D: its ends and width at each point."""
    lines = [
        "# The asymmetric window above D along the unidentified directions",
        "",
        f"Made by `{command}` from `{name}`: each combination its fit leaves",
        "unidentified (singular value, largest components in d ln p) stepped in ln p. Columns:",
        "V_A, V_C, V_D [m/s]; the curvature of D [1/mm^2] (< 0: subcritical); V_E, where the",
        "stable asymmetric cycles born at D first lose their stability [m/s], and the window",
        "V_E - V_D [m/s] (the paper: none, chaos at once).",
        "",
        "| direction | step | V_A | V_C | V_D | curvature | V_E | window |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in sorted(rows, key=lambda r: (r["direction"], r["step"])):
        lines.append(
            f"| {direction_name(row['direction'], combos)} | {row['step']:+.2f} | "
            f"{number(row, 'hopf_speed')} | {number(row, 'fold_speed')} | "
            f"{number(row, 'branch_point_speed')} | {number(row, 'branch_point_curvature')} | "
            f"{number(row, 'asymmetric_end_speed')} | {number(row, 'asymmetric_window')} |"
        )
    widths = [r["asymmetric_window"] for r in rows if r.get("asymmetric_window") is not None]
    if widths:
        lines += [
            "",
            f"The window at {len(widths)} of {len(rows)} points: {min(widths):.3f} to "
            f"{max(widths):.3f} m/s (at the base point "
            f"{number(next(r for r in rows if r['direction'] < 0), 'asymmetric_window')}).",
        ]
    return "\n".join(lines) + "\n"


def report(
    rows: list[dict[str, Any]],
    combos: list[dict[str, Any]],
    name: str,
    command: str,
    path_start: float,
) -> str:
    lines = [
        "# The motion above D along the unidentified directions",
        "",
        f"Made by `{command}` from `{name}`: each combination its fit leaves",
        "unidentified (singular value, largest components in d ln p) stepped in ln p. Columns:",
        "V_A, V_C, V_D [m/s]; the curvature of D [1/mm^2] (< 0: subcritical); the class a path",
        f"from {path_start:g} m/s reaches at 125.5 and 127 m/s (steps of 0.5 m/s, from 12 mm);",
        "the class the down path from 127 m/s (from 12 mm there) reaches at 124.5 m/s, and where",
        "it turns symmetric [m/s] (symmetric irregular motion counts as symmetric).",
        "",
        "| direction | step | V_A | V_C | V_D | curvature | at 125.5 | at 127 | down: at 124.5 "
        "| turns symmetric |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]

    for row in sorted(rows, key=lambda r: (r["direction"], r["step"])):
        lines.append(
            f"| {direction_name(row['direction'], combos)} | {row['step']:+.2f} | "
            f"{number(row, 'hopf_speed')} | "
            f"{number(row, 'fold_speed')} | {number(row, 'branch_point_speed')} | "
            f"{number(row, 'branch_point_curvature', 3)} | "
            f"{row.get('attractor@125.5_up', '-')} | {row.get('attractor@127_up', '-')} | "
            f"{row.get('attractor@124.5_down', '-')} | {number(row, 'hysteresis_end@127')} |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--steps", type=float, nargs="+", default=[-0.2, -0.1, 0.1, 0.2])
    parser.add_argument("--base", type=Path, help="a calibration document or record log")
    parser.add_argument(
        "--path-start", type=float, default=124.0, help="where the up paths start [m/s]"
    )
    parser.add_argument(
        "--window",
        action="store_true",
        help="map the window of asymmetric cycles above D (V_E - V_D) instead of the motion",
    )
    args = parser.parse_args()
    name, base, combos = base_of(args.base)
    suffix = ("" if args.base is None else f"-{name}") + (
        "-window"
        if args.window
        else ("" if args.path_start == 124.0 else f"-from-{args.path_start:g}")
    )
    cache = ROOT / ".cache" / f"unidentified-map{suffix}.jsonl"
    written = ROOT / f"docs/validation/unidentified-map{suffix}.md"
    command = " ".join(
        [
            COMMAND,
            f"--steps {' '.join(f'{s:g}' for s in args.steps)}",
            "--window" if args.window else f"--path-start {args.path_start:g}",
            *([f"--base {args.base}"] if args.base is not None else []),
        ]
    )
    stored = [json.loads(line) for line in cache.read_text().splitlines()] if cache.exists() else []
    done = {(r["direction"], r["step"]) for r in stored}
    todo = [p for p in points(base, combos, args.steps) if (p[0], p[1]) not in done]
    cache.parent.mkdir(exist_ok=True)
    executor = ProcessExecutor(args.workers) if args.workers > 1 else SerialExecutor()
    with closing(executor), cache.open("a") as out:
        tasks = [Task(_point, (*p, None if args.window else args.path_start)) for p in todo]
        for _, row in executor.stream(tasks):
            stored.append(row)
            out.write(json.dumps(row) + "\n")
            out.flush()
            print(
                row["direction"],
                row["step"],
                row.get("branch_point_curvature"),
                row.get("asymmetric_window" if args.window else "attractor@125.5_up"),
                flush=True,
            )
    written.write_text(
        window_report(stored, combos, name, command)
        if args.window
        else report(stored, combos, name, command, args.path_start)
    )


if __name__ == "__main__":
    main()
