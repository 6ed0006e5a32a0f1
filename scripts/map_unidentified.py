"""What the motion just above D does along the parameter directions the nine published numbers
leave unidentified: from the ``gao2012`` preset, each combination its fit reports as not
identified (``fit.unidentified``: unit vectors in d ln(parameter), singular value at most
1e-3 of the largest, so the nine numbers stay put to first order) is stepped by ``--steps``
in ln(parameter); at each point the nine numbers' quantities, the curvature of D (its
criticality), the attractor a path from 124 m/s reaches at 125.5 and 127 m/s, and where the
down path from 127 m/s turns symmetric (the end of a hysteresis, if any).

    .venv/bin/python scripts/map_unidentified.py --workers 2

Every point is stored in ``.cache/unidentified-map.jsonl`` as it is made (a rerun takes them);
writes ``docs/validation/unidentified-map.md``. ``--base FILE``: from a calibration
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
MOTION = (
    Target("attractor", "stationary", speed=125.5, protocol={"start": 124.0, "dv": 0.5}),
    Target("attractor", "stationary", speed=127.0, protocol={"start": 124.0, "dv": 0.5}),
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


def stepped(base: BogieParams, combination: dict[str, float], step: float) -> BogieParams:
    return base.replace(
        **{name: getattr(base, name) * math.exp(step * c) for name, c in combination.items()}
    )


def _point(direction: int, step: float, params: BogieParams) -> Iterator[dict[str, Any]]:
    """In a worker: one point of the map (the failure's reason where the model has none)."""
    found: dict[str, Any] = {"direction": direction, "step": step}
    started = time.process_time()
    try:
        found.update(model_quantities(params, STATIC))
    except BogieError as exc:
        found["failure"] = str(exc)
    try:
        found.update(motion_quantities(params, MOTION, v_min=110.0))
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


def report(
    rows: list[dict[str, Any]], combos: list[dict[str, Any]], name: str, command: str
) -> str:
    lines = [
        "# The motion above D along the unidentified directions",
        "",
        f"Made by `{command}` from `{name}`: each combination its fit leaves",
        "unidentified (singular value, largest components in d ln p) stepped in ln p. Columns:",
        "V_A, V_C, V_D [m/s]; the curvature of D [1/mm^2] (< 0: subcritical); the class a path",
        "from 124 m/s reaches at 125.5 and 127 m/s; where the down path from 127 m/s turns",
        "symmetric [m/s].",
        "",
        "| direction | step | V_A | V_C | V_D | curvature | at 125.5 | at 127 | down from 127 |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def number(row: dict[str, Any], key: str, digits: int = 3) -> str:
        value = row.get(key)
        return "-" if value is None else f"{value:.{digits}f}"

    for row in sorted(rows, key=lambda r: (r["direction"], r["step"])):
        k = row["direction"]
        name = (
            "base"
            if k < 0
            else f"{k}: "
            + ", ".join(
                f"{n} {c:+.2f}"
                for n, c in sorted(
                    combos[k]["combination"].items(), key=lambda item: -abs(item[1])
                )[:3]
            )
        )
        lines.append(
            f"| {name} | {row['step']:+.2f} | {number(row, 'hopf_speed')} | "
            f"{number(row, 'fold_speed')} | {number(row, 'branch_point_speed')} | "
            f"{number(row, 'branch_point_curvature', 3)} | "
            f"{row.get('attractor@125.5_up', '-')} | {row.get('attractor@127_up', '-')} | "
            f"{number(row, 'hysteresis_end@127')} |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--steps", type=float, nargs="+", default=[-0.2, -0.1, 0.1, 0.2])
    parser.add_argument("--base", type=Path, help="a calibration document or record log")
    args = parser.parse_args()
    name, base, combos = base_of(args.base)
    suffix = "" if args.base is None else f"-{name}"
    cache = ROOT / ".cache" / f"unidentified-map{suffix}.jsonl"
    written = ROOT / f"docs/validation/unidentified-map{suffix}.md"
    command = COMMAND if args.base is None else f"{COMMAND} --base {args.base.name}"
    stored = [json.loads(line) for line in cache.read_text().splitlines()] if cache.exists() else []
    done = {(r["direction"], r["step"]) for r in stored}
    todo = [p for p in points(base, combos, args.steps) if (p[0], p[1]) not in done]
    cache.parent.mkdir(exist_ok=True)
    executor = ProcessExecutor(args.workers) if args.workers > 1 else SerialExecutor()
    with closing(executor), cache.open("a") as out:
        for _, row in executor.stream([Task(_point, p) for p in todo]):
            stored.append(row)
            out.write(json.dumps(row) + "\n")
            out.flush()
            print(
                row["direction"],
                row["step"],
                row.get("branch_point_curvature"),
                row.get("attractor@125.5_up"),
                flush=True,
            )
    written.write_text(report(stored, combos, name, command))


if __name__ == "__main__":
    main()
