"""Search the directions the nine published numbers leave unidentified for a bogie whose motion
from 124 to 126 m/s is the paper's: a seeded (1+lambda) evolution strategy in the unidentified
combinations of a fit (``--base``, as ``map_unidentified.py --base``; default the gao2012
preset's), from a centre bogie (``--centre``, a parameter set; default the base's own
parameters).

Each candidate is the centre moved by ``--sigma`` (in ln p, a normal draw over the
combinations). It is scored in stages, so that only bogies near the nine numbers pay for their
motion:

1. V_A, V_C and V_D (the published values and tolerances the gao2012 fit asks for); a
   candidate missing one is not scored further.
2. The report's checks of the motion above D (``CHECKS`` of ``validation_report.py``, the
   attractors of the paths up from 124 and down from 126 m/s from 12 mm, and where the down
   path turns symmetric): the score is the sum of each attractor's mismatch (the share of kind,
   symmetry and period it lacks) and half the miss of that end [m/s].
3. Where every attractor is the paper's: the Lyapunov exponents at 125.5 m/s, reported.

The best candidate of a generation replaces the centre if it scores lower; sigma grows by 1.2
on a success and shrinks by 0.7 on a failure.

    .venv/bin/python scripts/search_above_d.py --workers 2
    .venv/bin/python scripts/search_above_d.py --workers 2 \\
        --base calibrations/logs/gao2012-subcritical-d-weighted.jsonl \\
        --centre calibrations/gao2012-subcritical-d-weighted-window-narrowed.json

Every candidate is stored in ``.cache/search-above-d-NAME.jsonl`` as it is made (a rerun with
the same seed takes them); writes its report in docs/validation (``search-above-d-NAME``) and
the best bogie as a parameter set in ``calibrations/NAME-above-d-searched.json`` (NAME: the
centre's file, or the base's).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Iterator
from contextlib import closing
from pathlib import Path
from typing import Any

import numpy as np

from bogie.dynamics.executors import ProcessExecutor, SerialExecutor, Task
from bogie.errors import BogieError
from bogie.model.params import PARAMETER_NAMES, BogieParams
from bogie.studies.calibrate import model_quantities, motion_quantities
from bogie.studies.motion_targets import AttractorClass

sys.path.insert(0, str(Path(__file__).resolve().parent))
from map_unidentified import base_of, shifted
from narrow_window import PUBLISHED, misses, shift_key
from validation_report import CHECKS

ROOT = Path(__file__).resolve().parent.parent
COMMAND = "python scripts/search_above_d.py --workers 2"
STATIC = ("hopf_speed", "fold_speed", "branch_point_speed", "branch_point_criticality")
MOTION = [target for _, target in CHECKS if target.quantity != "lyapunov"]
LYAPUNOV = [target for _, target in CHECKS if target.quantity == "lyapunov"]
V_MIN = 110.0  # [m/s]: where a down path that has not turned symmetric stops


def motion_score(found: dict[str, Any]) -> float:
    """The sum of the attractors' mismatches and half the miss of the path's end [m/s] (as at
    ``V_MIN`` where it never ends): the end is the one measure that is not a class, so it leads the
    search where the classes stay the same."""
    score = 0.0
    for target in MOTION:
        if target.quantity == "attractor":
            wanted = AttractorClass.parse(target.value)
            score += wanted.mismatch(AttractorClass.parse(found[target.key]))
        else:
            value = found.get(target.key)
            score += 0.5 * abs((V_MIN if value is None else value) - float(target.value))
    return score


def _candidate(index: int, params: BogieParams) -> Iterator[dict[str, Any]]:
    """In a worker: one candidate's stages (see the module docstring)."""
    found: dict[str, Any] = {"index": index}
    started = time.process_time()
    try:
        found.update(model_quantities(params, STATIC))
        if misses(found) <= 1.0:
            try:
                found.update(motion_quantities(params, MOTION, v_min=V_MIN))
            except BogieError as exc:  # (a path end never reached)
                found["motion_failure"] = str(exc)
                found.update(
                    motion_quantities(params, [t for t in MOTION if t.quantity == "attractor"])
                )
            found["score"] = motion_score(found)
            if all(
                AttractorClass.parse(t.value).mismatch(AttractorClass.parse(found[t.key])) == 0
                for t in MOTION
                if t.quantity == "attractor"
            ):
                found.update(motion_quantities(params, LYAPUNOV))
    except BogieError as exc:
        found["failure"] = str(exc)
    found["cpu_s"] = time.process_time() - started
    yield found


def _met(target: Any, row: dict[str, Any]) -> bool:
    wanted, found = AttractorClass.parse(target.value), row.get(target.key)
    return found is not None and wanted.mismatch(AttractorClass.parse(found)) == 0


def score_of(row: dict[str, Any]) -> float:
    return float(row.get("score", math.inf))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--base", type=Path, help="a calibration document or record log (default: gao2012's fit)"
    )
    parser.add_argument("--centre", type=Path, help="a parameter set to start from")
    parser.add_argument("--sigma", type=float, default=0.03)
    parser.add_argument("--offspring", type=int, default=4)
    parser.add_argument("--generations", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    name, base, combos = base_of(args.base)
    if args.centre is not None:
        base = BogieParams.model_validate(json.loads(args.centre.read_text())["values"])
    names = [n for n in PARAMETER_NAMES if n != "spin_preload"]
    vectors = np.array([[c["combination"].get(n, 0.0) for n in names] for c in combos])
    label = args.centre.stem if args.centre is not None else name
    cache = ROOT / ".cache" / f"search-above-d-{label}.jsonl"
    stored = [json.loads(line) for line in cache.read_text().splitlines()] if cache.exists() else []
    known = {r["key"]: r for r in stored}
    executor = ProcessExecutor(args.workers) if args.workers > 1 else SerialExecutor()
    random = np.random.default_rng(args.seed)

    def evaluate(shifts: list[np.ndarray], generation: int) -> list[dict[str, Any]]:
        keys = [shift_key(s) for s in shifts]
        todo = [(k, s) for k, s in dict(zip(keys, shifts, strict=True)).items() if k not in known]
        tasks = [
            Task(_candidate, (i, shifted(base, dict(zip(names, s, strict=True)))))
            for i, (_, s) in enumerate(todo)
        ]
        with cache.open("a") as out:
            for _, row in executor.stream(tasks):
                key, shift = todo[row["index"]]
                row.update(
                    key=key,
                    generation=generation,
                    shift=dict(zip(names, shift.tolist(), strict=True)),
                )
                known[key] = row
                out.write(json.dumps(row) + "\n")
                out.flush()
                print(generation, f"{misses(row):.2f}", row.get("score"), flush=True)
        return [known[k] for k in keys]

    cache.parent.mkdir(exist_ok=True)
    centre = np.zeros(len(names))
    sigma = args.sigma
    history: list[dict[str, Any]] = []
    with closing(executor):
        (best,) = evaluate([centre], 0)
        start = best
        for generation in range(1, args.generations + 1):
            draws = random.standard_normal((args.offspring, len(vectors)))
            moves = [sigma * (d / math.sqrt(len(vectors))) @ vectors for d in draws]
            rows = evaluate([centre + m for m in moves], generation)
            found = min(zip(rows, moves, strict=True), key=lambda c: score_of(c[0]))
            better = score_of(found[0]) < score_of(best)
            history.append(
                {
                    "generation": generation,
                    "sigma": sigma,
                    "scores": [score_of(r) for r in rows],
                    "taken": better,
                }
            )
            if better:
                best, centre = found[0], centre + found[1]
                sigma *= 1.2
            else:
                sigma *= 0.7
            if score_of(best) == 0.0:
                break
    (ROOT / f"docs/validation/search-above-d-{label}.md").write_text(
        report(label, name, args, start, best, history, list(known.values()))
    )
    searched = shifted(base, best.get("shift", {}))
    parameter_set = {
        "name": "gao2012",
        "description": f"the bogie nearest the paper's motion above D (score {score_of(best):.3f})"
        f" found from {label} along the directions the nine numbers of {name} leave "
        f"unidentified, by {command_of(args)}",
        "values": searched.model_dump(),
    }
    written = ROOT / "calibrations" / f"{label}-above-d-searched.json"
    written.write_text(json.dumps(parameter_set, indent=2) + "\n")


def command_of(args: argparse.Namespace) -> str:
    base = f" --base {args.base}" if args.base is not None else ""
    centre = f" --centre {args.centre}" if args.centre is not None else ""
    return (
        f"{COMMAND}{base}{centre} --sigma {args.sigma:g} --offspring "
        f"{args.offspring} --generations {args.generations} --seed {args.seed}"
    )


def report(
    label: str,
    name: str,
    args: argparse.Namespace,
    start: dict[str, Any],
    best: dict[str, Any],
    history: list[dict[str, Any]],
    rows: list[dict[str, Any]],
) -> str:
    columns = [t.key for t in MOTION]

    def line(row: dict[str, Any], what: str) -> str:
        speeds = " | ".join(f"{row.get(k, math.nan):.4f}" for k in PUBLISHED)
        motion = " | ".join(
            str(row.get(k, "-")) if not isinstance(row.get(k), float) else f"{row[k]:.3f}"
            for k in columns
        )
        return f"| {what} | {speeds} | {misses(row):.2f} | {motion} | {score_of(row):.3f} |"

    scored = [r for r in rows if math.isfinite(score_of(r))]
    lyapunov = [t.key for t in LYAPUNOV]
    lines = [
        "# A search for the paper's motion above D along the unidentified directions",
        "",
        f"Made by `{command_of(args)}`: from `{label}`, along the combinations the fit",
        f"`{name}` leaves unidentified, a (1+{args.offspring}) evolution strategy (see the",
        "script's docstring). Score: the sum of the mismatches of the paper's attractors (the",
        "report's checks: paths up from 124 and down from 126 m/s from 12 mm) and half the",
        "miss of where the down path turns symmetric [m/s]; 0 is the paper.",
        "",
        f"{len(rows)} candidates, {len(scored)} of them within the tolerances of V_A, V_C and "
        f"V_D; {sum(r.get('cpu_s', 0.0) for r in rows) / 3600:.2f} CPU hours. Of those, the "
        "paper's attractor was met by: "
        + "; ".join(
            f"{t.key} ({t.value}) {sum(_met(t, r) for r in scored)}"
            for t in MOTION
            if t.quantity == "attractor"
        )
        + ".",
        "",
        "| point | V_A | V_C | V_D | largest miss (of its tolerance) | "
        + " | ".join(columns)
        + " | score |",
        "|---|---|---|---|---|" + "---|" * len(columns) + "---|",
        line(start, "start"),
        line(best, "best"),
        "",
        "| generation | sigma [ln p] | scores | taken |",
        "|---|---|---|---|",
    ]
    for entry in history:
        scores = ", ".join(f"{s:.2f}" if math.isfinite(s) else "-" for s in entry["scores"])
        lines.append(
            f"| {entry['generation']} | {entry['sigma']:.4f} | {scores} | "
            f"{'yes' if entry['taken'] else 'no'} |"
        )
    finalists = [r for r in rows if lyapunov[0] in r]
    if finalists:
        lines += [
            "",
            "Candidates with every attractor as the paper's, and their exponents at 125.5 m/s "
            "(paper: 0.2544, -0.0011, -0.2729 1/s):",
            "",
            "| candidate | score | " + " | ".join(lyapunov) + " |",
            "|---|---|" + "---|" * len(lyapunov),
        ]
        for row in finalists:
            exponents = " | ".join(f"{row[k]:+.4f} ± {row[k + '_spread']:.4f}" for k in lyapunov)
            lines.append(
                f"| {row['generation']}/{row['index']} | {score_of(row):.3f} | {exponents} |"
            )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
