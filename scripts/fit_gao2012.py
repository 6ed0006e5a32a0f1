"""Fit the ``gao2012`` preset: the paper's printed values as printed, the masses, inertias,
suspension and geometry it does not print fitted to its published results (docs/model.md section 9)
by the calibration of ``calibrations/gao2012.json``, for four forms of the model (``FORMS``):
the spin creepage with the constant spin of the centred contact (``spin_preload`` true: the
equations as printed) or without it, and the flange stiffness ``k0`` as printed or ten times
softer. The form with the lowest cost (all section 9 targets, the Hopf type and the symmetry
margin of the stable symmetric cycles included) becomes the preset.

    .venv/bin/python scripts/fit_gao2012.py --workers 2

Every evaluation is stored in ``.cache/gao2012-<form>.jsonl`` as it is made: a rerun resumes
(and a finished fit is replayed in seconds). Writes ``bogie/model/presets/gao2012.json`` with,
for every value, "paper" or "fitted", the bounds' sources, and the fit's residuals and cost.
The weights of ``calibrations/gao2012.json`` are 1 / the tolerance each value is asked to
match within (V_A 0.05 %, the Hopf frequency 0.2 %, V_C and V_D 0.5 %, the rest
1 %): a residual at most 1 is a value reproduced.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from contextlib import closing
from pathlib import Path
from typing import Any

from bogie.dynamics.executors import ProcessExecutor, SerialExecutor
from bogie.errors import InputError
from bogie.model import presets
from bogie.model.params import PARAMETER_NAMES
from bogie.studies.calibrate import Calibration, CalibrationOptions, calibrate, request_record

ROOT = Path(__file__).resolve().parent.parent
REQUEST = ROOT / "calibrations" / "gao2012.json"
CACHE = ROOT / ".cache"
PRESET = ROOT / "bogie" / "model" / "presets" / "gao2012.json"
COMMAND = "python scripts/fit_gao2012.py --workers 2"

# Where each bound comes from: the range of two-axle passenger bogies in published data sets
# and handbooks; the bounds are engineering judgement spanning them, not measured values.
# "Manchester": the passenger vehicle of the Manchester benchmarks (Iwnicki 1999), where it
# gives the value.
HANDBOOK = (
    "Iwnicki (ed.), Handbook of Railway Vehicle Dynamics (2006); the Manchester "
    "benchmark passenger vehicle (Iwnicki 1999); Cooperrider's bogie (1972)"
)
BOUND_NOTES = {
    "W": "axle load 10.2 to 17.3 t: passenger coaches to locomotives",
    "a0": "standard gauge: contact points 1.48 to 1.52 m apart",
    "r0": "wheel diameters 840 to 1000 mm (new to worn)",
    "mw": "solid wheelsets with axle boxes, brake discs: 1.0 to 2.2 t (Manchester: 1813 kg)",
    "iwz": "wheelset yaw inertia 500 to 1400 kg m^2",
    "iwy": "wheelset spin inertia 70 to 160 kg m^2",
    "mt": "welded passenger bogie frames 1.5 to 4 t (Manchester: 2615 kg)",
    "itx": "frame roll inertia 1000 to 3500 kg m^2",
    "itz": "frame yaw inertia 1200 to 4500 kg m^2",
    "kpx": "primary longitudinal stiffness per axle box 5 to 50 MN/m (rubber to guided)",
    "kpy": "primary lateral stiffness per axle box 1 to 20 MN/m",
    "kpz": "primary vertical stiffness per axle box 0.3 to 2 MN/m (Manchester: 1.2 MN/m)",
    "cpy": "primary lateral damping per axle box 0 to 20 kN s/m",
    "cpz": "primary vertical dampers 0 to 30 kN s/m (Manchester: 4 kN s/m)",
    "ksx": "secondary longitudinal stiffness per side 0.1 to 0.5 MN/m (air springs)",
    "ksy": "secondary lateral stiffness per side 0.1 to 0.5 MN/m (air springs)",
    "ksz": "secondary vertical stiffness per side 0.15 to 0.6 MN/m (Manchester: 0.43 MN/m)",
    "csx": "yaw dampers per side 0 to 500 kN s/m (0: none)",
    "csy": "secondary lateral dampers per side 10 to 60 kN s/m",
    "csz": "secondary vertical dampers per side 0 to 60 kN s/m (Manchester: 20 kN s/m)",
    "dw": "primary springs 0.9 to 1.1 m from the centre line",
    "ds": "secondary springs 0.9 to 1.3 m from the centre line",
    "lt": "wheelbase 2.0 to 3.0 m (Manchester: 2.56 m)",
    "htw": "frame centre 0 to 0.3 m above the primary lateral force line",
    "hbt": "secondary lateral force line 0.2 to 0.7 m above the frame centre",
}
PAPER = ("lam", "delta0", "eps0", "sigma", "k0", "eta", "f11", "f22", "f23", "f33", "mu")
# The model forms fitted, as hypotheses: the spin creepage with and without the constant spin
# of the centred contact, the flange stiffness as printed (14.6e7 N/m) and ten times softer
# (1.46e7 N/m, the Cooperrider value: a possible misprint, the printed one gives about 131 kN
# of flange force at D on a 65 kN wheel load).
# Each form: its changes to the request's bogie (which is without the preload, k0 as printed),
# and its budget. With the soft flange the start (the reference values) has no D below
# 160 m/s: the least squares cannot start there, a search over the bounds comes first. The
# other forms' budgets are smaller than the first's: they serve to compare, not to ship.
PRINTED_K0, SOFT_K0 = 1.46e8, 1.46e7
SEARCH = {"population": 16, "generations": 2, "seed": 2012}
FORMS: dict[str, dict[str, Any]] = {
    "without-preload": {"overrides": {}},
    "with-preload": {"overrides": {"spin_preload": True}, "max_evaluations": 100},
    "without-preload-soft-flange": {
        "overrides": {"k0": SOFT_K0},
        "search": SEARCH,
        "max_evaluations": 60,
    },
    "with-preload-soft-flange": {
        "overrides": {"spin_preload": True, "k0": SOFT_K0},
        "search": SEARCH,
        "max_evaluations": 60,
    },
}


def fit(form: str, workers: int) -> tuple[CalibrationOptions, Calibration, float]:
    """The calibration of one form, resumed from (and stored in) its cache file."""
    data = json.loads(REQUEST.read_text(encoding="utf-8"))
    data["params"]["overrides"].update(FORMS[form]["overrides"])
    data.update({k: v for k, v in FORMS[form].items() if k != "overrides"})
    request = CalibrationOptions.model_validate(data)
    log = CACHE / f"gao2012-{form}.jsonl"
    header = {"type": "request", "request": request_record(request)}
    stored: list[dict[str, Any]] = []
    earlier = 0.0  # seconds spent by the runs that made the stored evaluations
    if log.exists():
        lines = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
        if lines and lines[0] == header:
            stored = [r for r in lines[1:] if r.get("type") == "evaluation"]
            earlier = sum(r["seconds"] for r in lines[1:] if r.get("type") == "timing")
    CACHE.mkdir(exist_ok=True)
    started = time.perf_counter()
    executor = ProcessExecutor(workers) if workers > 1 else SerialExecutor()
    with closing(executor), log.open("a" if stored else "w", encoding="utf-8") as out:
        if not stored:
            out.write(json.dumps(header) + "\n")
        try:
            for item in calibrate(request, executor=executor, resume=stored):
                if isinstance(item, Calibration):
                    return request, item, earlier + time.perf_counter() - started
                if not item.stored:
                    out.write(json.dumps(item.as_dict()) + "\n")
                    out.flush()
                print(
                    f"{form}: {item.index:4d} {item.purpose:11s} cost {item.cost:.6g}"
                    + (f" ({item.failure})" if item.failure else ""),
                    flush=True,
                )
        finally:  # this run's time, also when interrupted: the fit's cost is their sum
            out.write(
                json.dumps({"type": "timing", "seconds": time.perf_counter() - started}) + "\n"
            )
    raise RuntimeError("the calibration ended without a result")


def preset_document(
    request: CalibrationOptions,
    result: Calibration,
    form: str,
    costs: dict[str, Any],
    wall: float,
    workers: int,
) -> dict[str, Any]:
    fitted = {u["name"] for u in result.unknowns}
    # spin_preload: the form the fit chose (the printed one is true); k0 as printed unless the
    # soft flange won.
    soft = result.params.k0 != PRINTED_K0
    chosen = {"spin_preload"} | ({"k0"} if soft else set())
    sources = {
        n: "paper" if n in set(PAPER) - chosen else "fitted" if n in fitted | chosen else "spec"
        for n in PARAMETER_NAMES
    }
    notes = {
        u["name"]: f"bounds [{u['low']:g}, {u['high']:g}]: {BOUND_NOTES[u['name']]}"
        + (f"; ON THE {u['at_bound'].upper()} BOUND" if u["at_bound"] else "")
        for u in result.unknowns
    }
    notes["spin_preload"] = (
        f"{'with' if result.params.spin_preload else 'without'} the constant spin creepage "
        f"of the centred contact: the form with the lowest cost (costs: {costs})"
    )
    notes["bounds"] = (
        f"the bounds span typical two-axle passenger bogies as in {HANDBOOK}; "
        "engineering judgement, not checked value by value against them"
    )
    notes["k0"] = (
        "1.46e7 N/m, the Cooperrider value, in place of the printed 14.6e7 N/m: the form with "
        f"the lowest cost ({costs})"
        if soft
        else "printed so (14.6e7 N/m); 1.46e7 N/m is the Cooperrider value"
    )
    for name in sources:
        if sources[name] == "spec":
            notes[name] = (
                "not printed and not fitted: the starting value of docs/model.md section 7"
            )
    summary = result.as_dict()
    return {
        "format": presets.FORMAT,
        "version": 1,
        "description": "Gao, Li & Yue (2012): the printed contact parameters as printed, the "
        "masses, inertias, suspension and geometry fitted to the paper's published results "
        f"(docs/model.md section 9) within passenger-bogie bounds; form {form}.",
        "values": result.params.model_dump(),
        "sources": sources,
        "notes": notes,
        "fit": {
            "command": COMMAND,
            "request": request_record(request),
            "form": form,
            "forms": costs,
            "converged": summary["converged"],
            "message": summary["message"],
            "evaluations": summary["evaluations"],
            "wall_time_s": round(wall, 1),
            "workers": workers,
            "cost": summary["cost"],
            "targets": summary["targets"],
            "unknowns_on_bounds": [u["name"] for u in result.unknowns if u["at_bound"]],
            "singular_values": summary["singular_values"],
            "unidentified": summary["unidentified"],
        },
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--form", choices=[*FORMS, "all"], default="all")
    args = parser.parse_args()
    forms = list(FORMS) if args.form == "all" else [args.form]
    results, unreachable = {}, {}
    for form in forms:
        try:
            results[form] = fit(form, args.workers)
        except InputError as exc:  # (a form whose search found no bogie with the targets)
            print(f"\n{form}: no fit: {exc}")
            unreachable[form] = str(exc)
    for form, (_, result, wall) in results.items():
        print(
            f"\n{form}: cost {result.cost:.6g}, {result.evaluations} evaluations, "
            f"{wall:.0f} s on {args.workers} workers: {result.message}"
        )
        for t in result.targets:
            error = t["relative_error"]
            shown = f"{error:+.3%}" if error is not None else ("met" if t["met"] else "NOT met")
            print(f"  {t['key']:24s} {t['computed']!s:>22s} {shown}")
    costs: dict[str, Any] = {form: round(r.cost, 6) for form, (_, r, _) in results.items()}
    costs.update({form: "no candidate has the targets" for form in unreachable})
    best = min(results, key=lambda form: results[form][1].cost)
    request, result, wall = results[best]
    document = preset_document(request, result, best, costs, wall, args.workers)
    PRESET.write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")
    print(f"\nwrote {PRESET.relative_to(ROOT)} ({best})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
