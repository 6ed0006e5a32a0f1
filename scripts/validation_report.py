"""Regenerate the validation report ``docs/validation.md`` and its figures
``docs/validation/*.png``: every published number of Gao, Li & Yue (2012) (docs/model.md section 9)
beside the one computed with the ``gao2012`` preset, with the first fit ``gao2012-v1`` and with
``reference``, the checks it was not fitted to (the motion above D), its robustness, and the
paper's figures redone with ``gao2012`` (continuation, root locus, cycles near C, up and down sweeps
with their resultant diagrams, the cycle and spectrum at 125 m/s, the hysteresis at D, and
the motion above D: phase portraits, sections, spectra and Lyapunov exponents where the
diagram changes).

    .venv/bin/python scripts/validation_report.py --workers 2

The computed results are kept in ``.cache/validation/`` (delete it to recompute everything);
the pictures are drawn by Debian's chromium (``apt-get install chromium``). About 25 minutes
on two cores from scratch.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path
from typing import Any

from bogie.errors import BogieError
from bogie.model import presets
from bogie.model.layout import state
from bogie.model.params import BogieParams
from bogie.studies.analyze import AnalyzeOptions, analyze
from bogie.studies.branches import continuation_document, tree_records
from bogie.studies.calibrate import (
    QUANTITIES,
    CalibrationOptions,
    Target,
    model_quantities,
    motion_quantities,
)
from bogie.studies.continuation import ContinuationOptions, branch_settings, start_from_hopf
from bogie.studies.figures import (
    analysis_figure,
    branch_figure,
    cycles_figure,
    resultant_diagram,
    root_locus_figure,
    save_png,
    sections_figure,
)
from bogie.studies.motion_targets import AttractorClass
from bogie.studies.stationary import hopf_point, hopf_record, stationary_records
from bogie.studies.sweep import (
    SweepOptions,
    SweepResult,
    record_from_dict,
    record_to_dict,
    sweep,
)

ROOT = Path(__file__).resolve().parent.parent
CACHE = ROOT / ".cache" / "validation"
REQUEST = ROOT / "calibrations" / "gao2012.json"
COMMAND = "python scripts/validation_report.py --workers 2"
# The paper's speed ranges: the continuation, the sweeps (up to the top of its range above D),
# the window around D.
CONTINUATION = (40.0, 160.0, 1200)
SWEEP = (60.0, 160.0, 0.1)
AROUND_D = (120.0, 132.0, 0.02)
# The motion above D as the paper describes it, both ways, from the checks' 12 mm start.
ABOVE_D = (115.0, 160.0, 0.05)
KEEP = ("yt", "yw1")
ROBUST = 1e-2  # the relative change of each fitted parameter in the robustness check


def tag(params: BogieParams) -> str:
    """A short fingerprint of a bogie: the cache's results are kept per bogie, so that a
    refitted preset is computed anew."""
    text = json.dumps(params.model_dump(), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:10]


def cached(name: str, compute: Callable[[], Any]) -> Any:
    """The JSON result ``name`` from the cache, computed (and stored) when absent."""
    path = CACHE / f"{name}.json"
    if path.exists():
        return json.loads(path.read_text(encoding="utf-8"))
    started = time.perf_counter()
    value = compute()
    CACHE.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(value), encoding="utf-8")
    print(f"computed {name} in {time.perf_counter() - started:.0f} s", flush=True)
    return value


def published_targets() -> list[Target]:
    """Section 9's values, as the calibration of gao2012 asks for them (without its
    symmetry margin: a plausibility constraint of the fit, not a published value)."""
    request = CalibrationOptions.model_validate(json.loads(REQUEST.read_text(encoding="utf-8")))
    return [t.build() for t in request.targets if t.quantity != "symmetry_margin"]


def tolerance(target: Target) -> float | None:
    """The relative tolerance the value is asked to match within (1 / its weight)."""
    return None if isinstance(target.value, str) else 1.0 / target.weight


def value_table(name: str, params: BogieParams, targets: list[Target]) -> tuple[str, int, int]:
    """The markdown table of section 9 for one preset, and how many values it reproduces."""
    found = cached(f"{tag(params)}-quantities", lambda: model_quantities(params, targets))
    lines = [
        "| quantity | paper | computed | relative error | asked within | reproduced |",
        "|---|---|---|---|---|---|",
    ]
    met = 0
    for target in targets:
        computed = found[target.key]
        unit = QUANTITIES[target.quantity].unit
        if isinstance(target.value, str):
            ok = computed == target.value
            lines.append(
                f"| {target.key} | {target.value} | {computed} | | | {'yes' if ok else '**no**'} |"
            )
        else:
            scale = 1e3 if unit == "m" else 1.0
            shown = "mm" if unit == "m" else unit
            error = (computed - target.value) / target.value
            within = tolerance(target)
            ok = within is not None and abs(error) <= within
            lines.append(
                f"| {target.key} [{shown}] | {target.value * scale:.6g} | "
                f"{computed * scale:.6g} | {error:+.3%} | {within:.2%} | "
                f"{'yes' if ok else '**no**'} |"
            )
        met += ok
    hopf = found["hopf_frequency"] * 2 * math.pi
    lines.append(
        f"\nThe Hopf pair is ±{hopf:.4f}i 1/s (paper: ±16.5807i); D is a "
        f"{found['branch_point_kind'].replace('_', '-')} point."
    )
    return "\n".join(lines), met, len(targets)


# The paper's motion above D (docs/model.md section 9) as motion targets: what the fit was not
# fitted to. From 12 mm: a path up from 124 m/s and one down from 126 m/s, 30 s transient and
# 30 s recorded per speed in steps of 0.1 m/s; the exponents at 125.5 m/s from two states,
# 50 s transient, 300 s averaged.
CHECK_PATH = {"dv": 0.1, "transient": 30.0, "record": 30.0}
CHECK_STARTS = [{"yw1": 0.012}, {"yw1": 0.011, "yt": 0.001}]
CHECKS = (
    *(
        (
            "the motion at {v:g} m/s going up from 124 m/s",
            Target("attractor", paper, speed=v, protocol={"start": 124.0, **CHECK_PATH}),
        )
        for v, paper in (
            (124.5, "symmetric periodic"),
            (124.9, "symmetric periodic"),
            (125.5, "asymmetric irregular"),
            (125.8, "asymmetric irregular"),
        )
    ),
    *(
        (
            "the motion at {v:g} m/s coming down from 126 m/s",
            Target("attractor", paper, speed=v, protocol={"start": 126.0, **CHECK_PATH}),
        )
        for v, paper in ((124.5, "asymmetric irregular"), (124.2, "symmetric periodic"))
    ),
    (
        "where the down path from 126 m/s turns symmetric [m/s]",
        Target("hysteresis_end", 124.373, speed=126.0, protocol=CHECK_PATH),
    ),
    *(
        (
            f"Lyapunov exponent {k} at 125.5 m/s [1/s]",
            Target(
                "lyapunov",
                value,
                speed=125.5,
                protocol={
                    "exponent": k,
                    "starts": CHECK_STARTS,
                    "transient": 50.0,
                    "duration": 300.0,
                },
            ),
        )
        for k, value in ((1, 0.2544), (2, -0.0011), (3, -0.2729))
    ),
)


# The least squares asked for a subcritical D beside the nine numbers (the curvature of D
# below zero), from gao2012: its record logs in order (the second starts where a continuation
# of the first, not kept, ended: the start values in its request).
PUSH_LOGS = (
    "calibrations/logs/gao2012-subcritical-d.jsonl",
    "calibrations/logs/gao2012-subcritical-d-weighted.jsonl",
)
# The up paths whose motion at 125.5 m/s each point of it shows: from 12 mm at 124 m/s (the
# paper's protocol, as in CHECKS), and from 12 mm at 100 m/s, below the irregular attractors
# the later points have, through the stable symmetric cycles.
PUSH_PATHS = {
    "from 124 m/s": {"start": 124.0, **CHECK_PATH},
    "from 100 m/s": {"start": 100.0, "dv": 0.5, "transient": 30.0, "record": 30.0},
}


def push_points() -> list[dict[str, Any]]:
    """The points of the least squares that lowered its cost (its start and accepted steps),
    of every log of PUSH_LOGS: log, evaluation, parameters, quantities."""
    base = presets.get("gao2012")
    points = []
    for log in PUSH_LOGS:
        lines = [json.loads(line) for line in (ROOT / log).read_text().splitlines()]
        start = base.replace(**lines[0]["request"]["params"].get("overrides", {}))
        best = math.inf
        for e in lines[1:]:
            lowers = e.get("type") == "evaluation" and not e["failure"] and e["cost"] < best
            if lowers and e["purpose"] in ("start", "step"):
                best = e["cost"]
                points.append(
                    {
                        "log": log,
                        "index": e["index"],
                        "params": start.replace(**e["values"]),
                        "quantities": e["quantities"],
                    }
                )
    return points


def push_motion(params: BogieParams) -> dict[str, str]:
    """The attractor each path of PUSH_PATHS reaches at 125.5 m/s."""
    return {
        name: motion_quantities(
            params, [Target("attractor", "stationary", speed=125.5, protocol=path)], v_min=110.0
        )["attractor@125.5_up"]
        for name, path in PUSH_PATHS.items()
    }


def pooled(
    function: Callable[[BogieParams], Any], items: list[BogieParams], workers: int
) -> list[Any]:
    """``function`` of each item, on ``workers`` processes, in order."""
    with ProcessPoolExecutor(workers) as pool:
        return list(pool.map(function, items))


def push_text(points: list[dict[str, Any]], motions: list[dict[str, str]]) -> str:
    """The table of the least squares toward a subcritical D, point by point."""
    targets = published_targets()
    lines = [
        "| log | evaluation | curvature of D [1/mm^2] | V_D [m/s] | largest miss of the nine "
        "(of its tolerance) | "
        + " | ".join(f"at 125.5 m/s, up {name}" for name in PUSH_PATHS)
        + " |",
        "|---|---|---|---|---|" + "---|" * len(PUSH_PATHS),
    ]
    for point, motion in zip(points, motions, strict=True):
        q = point["quantities"]
        misses = [
            abs(q[t.key] - float(t.value)) / abs(float(t.value)) / tol
            for t in targets
            if (tol := tolerance(t)) is not None and t.key in q
        ]
        lines.append(
            f"| `{Path(point['log']).name}` | {point['index']} | "
            f"{q['branch_point_curvature']:+.3f} | {q['branch_point_speed']:.3f} | "
            f"{max(misses):.2f} | " + " | ".join(motion[name] for name in PUSH_PATHS) + " |"
        )
    return "\n".join(lines)


def motion_checks(params: BogieParams) -> dict[str, Any]:
    """The criticality of D and the motion targets of CHECKS, as the model has them."""
    found = model_quantities(params, ["branch_point_speed", "branch_point_criticality"])
    found.update(motion_quantities(params, [t for _, t in CHECKS], v_min=110.0))
    return found


def checks_text(found: dict[str, dict[str, Any]]) -> str:
    """The table of the checks the fit was not fitted to, the paper's motion above D, for
    each preset of ``found`` (name: its motion_checks)."""
    names = list(found)
    lines = [
        "| check | paper | " + " | ".join(f"`{n}`" for n in names) + " |",
        "|---|---|" + "---|" * len(names),
        "| how D breaks the symmetry (the curvature of the asymmetric cycles born there, "
        "[1/mm^2]) | subcritical: the symmetric attractor vanishes at D, asymmetric chaos "
        "at once | "
        + " | ".join(
            _shown(
                f["branch_point_criticality"] == "subcritical",
                f"{f['branch_point_criticality']} ({f['branch_point_curvature']:+.3g})",
            )
            for f in found.values()
        )
        + " |",
    ]
    for words, target in CHECKS:
        cells = [_check_cell(target, f) for f in found.values()]
        lines.append(
            f"| {words.format(v=target.speed)} | {target.value} | " + " | ".join(cells) + " |"
        )
    return "\n".join(lines)


def _shown(ok: bool, text: str) -> str:
    return text if ok else f"**{text}**"


def _check_cell(target: Target, found: dict[str, Any]) -> str:
    """One preset's result of one check, in bold where it does not agree with the paper."""
    computed = found[target.key]
    if target.quantity == "attractor":
        agrees = AttractorClass.parse(target.value).mismatch(AttractorClass.parse(computed))
        return _shown(agrees == 0.0, computed)
    if target.quantity == "lyapunov":
        spread = max(found[f"{target.key}_spread"], 0.01)
        allowed = max(0.3 * abs(float(target.value)), 0.01)
        # (initial states that disagree by more than the value's tolerance determine nothing)
        settled = spread <= allowed
        ok = settled and abs(computed - float(target.value)) <= max(spread, allowed)
        said = f"{computed:+.4f} (spread {found[f'{target.key}_spread']:.2g})"
        return _shown(ok, said if settled else f"{said}: the initial states disagree")
    return _shown(abs(computed - float(target.value)) <= 0.05, f"{computed:.3f}")


def continuation(params: BogieParams) -> dict[str, Any]:
    low, high, points = CONTINUATION
    options = ContinuationOptions(v_min=low, v_max=high, max_points=points, switch="D")
    hopf = hopf_point(params, options)
    settings = branch_settings(options)
    records = [hopf_record(params, hopf), *stationary_records(params, options)]
    start = start_from_hopf(params, options, hopf=hopf, settings=settings)
    records += tree_records(params, start, settings, switch=options.switch)
    settings_record = {"v_min": low, "v_max": high, "max_points": points, "switch": "D"}
    return continuation_document(settings_record, records, params)


def sweep_records(
    params: BogieParams,
    span: tuple[float, float, float],
    workers: int,
    times: tuple[float, float] = (10.0, 20.0),
    start: dict[str, float] | None = None,
) -> list[dict[str, Any]]:
    """Both ways over ``span`` (low, high, step), ``times`` (transient, recorded) per speed,
    from ``start`` (named state components; None: the sweep's default)."""
    low, high, step = span
    return [
        record_to_dict(r, KEEP)
        for r in sweep(
            params,
            SweepOptions(
                v_start=low,
                v_end=high,
                dv=step,
                direction="both",
                transient=times[0],
                record=times[1],
                keep=list(KEEP),
            ),
            None if start is None else state(**start),
            workers=workers,
        )
    ]


def motion_table(result: SweepResult) -> str:
    """Every change of the motion's kind, period and symmetry along both sweeps: the speed
    ranges of one classification, in the order each sweep meets them."""
    lines = ["| sweep | from [m/s] | to [m/s] | motion |", "|---|---|---|---|"]
    for direction in ("up", "down"):
        for a, b, label in result.ranges(direction):
            lines.append(f"| {direction} | {a:g} | {b:g} | {label} |")
    return "\n".join(lines)


def as_result(params: BogieParams, records: list[dict[str, Any]]) -> SweepResult:
    result = SweepResult(params, components=KEEP)
    for r in records:
        result.add(record_from_dict(r, KEEP))
    return result


def speeds_above_d(result: SweepResult, d: float, most: int = 6) -> list[float]:
    """Speeds where the up sweep's classification changes above D (the first speed of each
    new kind of motion), at most ``most`` of them spread over the range."""
    found = [t.after for t in result.transitions().get("up", []) if t.after > d]
    if len(found) > most:
        found = [found[round(k * (len(found) - 1) / (most - 1))] for k in range(most)]
    return found


def analysis_at(
    params: BogieParams,
    sweep_result: SweepResult,
    speed: float,
    picture: Path,
    direction: str = "up",
) -> dict[str, Any]:
    """The attractor the sweep in ``direction`` follows at ``speed``, from the state the sweep
    left there:
    its figure (phase portrait, time series, sections, spectrum, Lyapunov exponents) drawn to
    ``picture``, and a summary (cached)."""
    record = min(sweep_result.direction(direction), key=lambda r: abs(r.value - speed))

    def compute() -> dict[str, Any]:
        options = AnalyzeOptions(
            speed=record.value, transient=20.0, record=100.0, lyapunov=3, check=True
        )
        analysis = analyze(params, options, record.final_state)
        save_png(analysis_figure(analysis), picture, height=1000)
        spectrum, lyapunov = analysis.spectrum, analysis.lyapunov
        check = analysis.lyapunov_check
        return {
            "speed": record.value,
            "direction": direction,
            "label": analysis.attractor.classification.label,
            "symmetric": analysis.attractor.classification.symmetric,
            "base_frequency": None if spectrum is None else spectrum.base_frequency,
            "harmonics": [] if spectrum is None else list(spectrum.harmonics),
            "broadband": None if spectrum is None else spectrum.broadband,
            "lyapunov": None if lyapunov is None else lyapunov.exponents.tolist(),
            "lyapunov_error": None if lyapunov is None else lyapunov.error.tolist(),
            "lyapunov_check": None if check is None else check.exponents.tolist(),
            "picture": picture.name,
        }

    name = f"{tag(params)}-analysis-{direction}-{record.value:g}"
    if not picture.exists():
        (CACHE / f"{name}.json").unlink(missing_ok=True)
    return dict(cached(name, compute))


def special(tree: dict[str, Any], label: str) -> dict[str, Any] | None:
    return next(
        (p for p in tree["branch_periodic"] if p["special"] and p["special"]["label"] == label),
        None,
    )


def structure(params: BogieParams) -> dict[str, Any]:
    """The qualitative structure a fit must keep: the Hopf type, C, where the
    stable symmetric cycles from C end (D) and how, the criticality of D, and the motion
    0.5 m/s above D on a path up from 0.5 m/s below it (12 mm start, as the checks)."""
    try:
        found = model_quantities(
            params, ["hopf_type", "fold_speed", "branch_point_speed", "branch_point_criticality"]
        )
    except BogieError as exc:
        return {"failure": str(exc)}
    d = found["branch_point_speed"]
    above = round(d + 0.5, 1)
    target = Target(
        "attractor",
        "symmetric periodic",
        speed=above,
        protocol={"start": round(d - 0.5, 1), **CHECK_PATH},
    )
    try:
        motion = motion_quantities(params, [target])[target.key]
    except BogieError as exc:
        motion = f"failed: {exc}"
    return {**found, "above_d": above, "motion_above_d": motion}


def robustness(params: BogieParams, names: list[str], workers: int) -> list[dict[str, Any]]:
    """The structure of the preset, then with each fitted parameter changed by -1 % and +1 %
    (ROBUST), one at a time."""
    jobs = [(name, f) for name in names for f in (1 - ROBUST, 1 + ROBUST)]
    changed = [params.replace(**{name: getattr(params, name) * f}) for name, f in jobs]
    base, *rows = pooled(structure, [params, *changed], workers)
    return [
        base,
        *({"name": n, "factor": f, **row} for (n, f), row in zip(jobs, rows, strict=True)),
    ]


# How far V_D may move (relative) and still be the same D: a ±1 % change of one parameter
# moves the D of gao2012 by under 1 %; the windows that open elsewhere lie 30 % below it.
SAME_D = 0.02


def changes(base: dict[str, Any], row: dict[str, Any]) -> list[str]:
    """What differs from the preset's structure (empty: kept)."""
    if "failure" in row:
        return [row["failure"]]
    out = []
    if row["hopf_type"] != base["hopf_type"]:
        out.append(f"A {row['hopf_type']}")
    d0, d = base["branch_point_speed"], row["branch_point_speed"]
    if abs(d - d0) > SAME_D * d0 or row["branch_point_kind"] != base["branch_point_kind"]:
        out.append(f"the stable symmetric cycles end at {d:.2f} m/s ({row['branch_point_kind']})")
    elif row["branch_point_criticality"] != base["branch_point_criticality"]:
        out.append(f"D {row['branch_point_criticality']}")
    if _kind_of_motion(row["motion_above_d"]) != _kind_of_motion(base["motion_above_d"]):
        out.append(f"{row['motion_above_d']} above D")
    return out


def _kind_of_motion(found: str) -> str:
    """An attractor class without its period ("asymmetric periodic"), or the failure."""
    return found if found.startswith("failed") else " ".join(found.split()[:2])


def kept_cases(rows: list[dict[str, Any]]) -> tuple[int, int]:
    """Of the robustness rows (the preset's first), how many cases keep its structure, of
    how many."""
    return sum(not changes(rows[0], r) for r in rows[1:]), len(rows) - 1


def robustness_text(rows: list[dict[str, Any]], name: str, table: bool = True) -> str:
    """The robustness of one preset: each fitted parameter ±ROBUST, what changes (a table,
    or with ``table`` false only the count)."""
    base, cases = rows[0], rows[1:]
    kept, _ = kept_cases(rows)
    lines = [
        f"`{name}`: each fitted parameter changed by ±{ROBUST:.0%}, one at a time "
        f"({len(cases)} cases): its structure (A {base['hopf_type']}; C at "
        f"{base['fold_speed']:.2f} m/s; stable symmetric cycles from C to D at "
        f"{base['branch_point_speed']:.2f} m/s, {base['branch_point_kind']}, "
        f"{base['branch_point_criticality']}; {base['motion_above_d']} motion 0.5 m/s above D "
        f"on a path up) is kept in {kept} of {len(cases)} "
        f"({kept / len(cases):.0%}; a fit is asked to keep it in 90 %). D counts as kept "
        f"while it moves by under {SAME_D:.0%}.",
    ]
    if not table:
        return "\n".join(lines) + "\n"
    lines += [
        "",
        "| change | A | V_C [m/s] | V_D [m/s] | D | motion above D | what changes |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in cases:
        change = f"{r['name']} x {r['factor']:g}"
        if "failure" in r:
            lines.append(f"| {change} | | | | | | {r['failure']} |")
            continue
        what = "; ".join(changes(base, r)) or "nothing"
        lines.append(
            f"| {change} | {r['hopf_type']} | {r['fold_speed']:.3f} | "
            f"{r['branch_point_speed']:.3f} | {r['branch_point_kind']}, "
            f"{r['branch_point_criticality']} | {r['motion_above_d']} | {what} |"
        )
    return "\n".join(lines) + "\n"


# Why a fitted value may sit within 1 % of its range from a bound (the report lists every
# such value; one without a reason here is flagged).
NEAR_BOUND = 0.01
BOUND_REASONS: dict[str, str] = {
    "csx": "the fit starts from no yaw damper (docs/model.md section 7: csx = 0) and stays "
    "there: 20 kN s/m would raise V_A by 1.9 m/s, 40 times its tolerance, which the other "
    "values would have to undo",
    "itx": "the frame's roll inertia moves D (on gao2012, V_D falls by 0.46 m/s, 0.37 %, from "
    "1014 to 1500 kg m^2): the fit trades it against the other values that fix D, and its "
    "lower bound is the lightest frames' of the handbook range",
}


def near_bounds_text(preset: presets.Preset) -> str:
    """The fitted values within NEAR_BOUND of their range from a bound, with the reason."""
    fit = preset.fit or {}
    found = []
    for u in fit.get("request", {}).get("unknowns", []):
        value = getattr(preset.params, u["name"])
        at = (value - u["low"]) / (u["high"] - u["low"])
        if min(at, 1 - at) < NEAR_BOUND:
            side = "lower" if at < 0.5 else "upper"
            why = BOUND_REASONS.get(u["name"], "**no reason known: a bound worth revisiting**")
            found.append(
                f"- {u['name']} = {value:.6g}, {min(at, 1 - at):.2%} of its range "
                f"from its {side} bound: {why}"
            )
    if not found:
        return f"No fitted value lies within {NEAR_BOUND:.0%} of its range from a bound."
    return "\n".join(
        [f"Fitted values within {NEAR_BOUND:.0%} of their range from a bound:", "", *found]
    )


def margin_text(tree: dict[str, Any], fold: float, d: float) -> str:
    """How close the stable symmetric cycles of gao2012 between C and D come to breaking the
    symmetry: their half-period multiplier nearest to -1 (1 m/s and more below D, where it
    reaches -1)."""
    nearest, where = 0.0, None
    for p in tree["branch_periodic"]:
        if p["branch"] == 0 and p["stable"] and fold < p["value"] < d - 1.0:
            for re, im in p["half_multipliers"] or []:
                if abs(im) < 1e-9 and re < nearest:
                    nearest, where = re, p["value"]
    return (
        (
            f"The half-period multiplier nearest to -1 of the stable symmetric cycles between "
            f"C and D (up to 1 m/s below D) is {nearest:.4f}, at {where:.2f} m/s: there the "
            "cycles are close to breaking their symmetry."
        )
        if where
        else ""
    )


def transitions_text(result: SweepResult) -> str:
    lines = []
    for direction, found in result.transitions().items():
        for t in found:
            lines.append(f"- {direction}: {t.before:g} -> {t.after:g} m/s: {t.label}")
    return "\n".join(lines) or "- none"


# How the report names each preset it compares.
ROLES = {
    "gao2012": "the fit's targets",
    "gao2012-v1": "the first fit, kept to compare",
    "reference": "not fitted",
    "gao2012, window narrowed": "not fitted to them: moved along the directions they leave "
    "unidentified",
}
# Where the least squares asked the asymmetric window above D to close (its record log), and
# the bogie the descent along the unidentified directions narrowed it to (scripts/
# narrow_window.py: a parameter set).
WINDOW_LOG = ROOT / "calibrations/logs/gao2012-asymmetric-window.jsonl"
NARROWED = ROOT / "calibrations/gao2012-subcritical-d-weighted-window-narrowed.json"
WINDOW = ["branch_point_speed", "asymmetric_window", "branch_point_curvature"]
NARROW_REPORT = "validation/narrow-window-gao2012-subcritical-d-weighted.md"
# The evolution strategy's reports (scripts/search_above_d.py), from gao2012 and from the
# narrowed bogie.
SEARCHES = (
    "validation/search-above-d-gao2012.md",
    "validation/search-above-d-gao2012-subcritical-d-weighted-window-narrowed.md",
)


def window_text(pushed: BogieParams, narrowed: BogieParams) -> str:
    """The section on the asymmetric window above D: the least squares' attempt and the
    descent along the unidentified directions, with the window at both ends."""
    at = {
        name: cached(f"{tag(p)}-window-ends", partial(model_quantities, p, WINDOW))
        for name, p in (("pushed", pushed), ("narrowed", narrowed))
    }
    records = [json.loads(line) for line in WINDOW_LOG.read_text().splitlines()]
    result = records[-1]
    (window,) = [t for t in result["targets"] if t["quantity"] == "asymmetric_window"]
    evaluations = sum(1 for r in records if r.get("type") == "evaluation")
    widths = [
        r["quantities"]["asymmetric_window"]
        for r in records
        if r.get("type") == "evaluation" and "asymmetric_window" in (r.get("quantities") or {})
    ]

    def ends(found: dict[str, Any]) -> str:
        return (
            f"{found['asymmetric_window']:.3f} m/s (D at {found['branch_point_speed']:.3f}, "
            f"V_E at {found['asymmetric_end_speed']:.3f} m/s, a "
            f"{found['asymmetric_end_speed_kind'].replace('_', ' ')}, curvature "
            f"{found['branch_point_curvature']:+.4f} per mm^2)"
        )

    return "\n".join(
        [
            "### The asymmetric window above D",
            "",
            "The paper's motion leaves D at once into chaos; at the end of the least squares "
            "above, the stable asymmetric cycles born at D last for "
            + ends(at["pushed"])
            + " (`asymmetric_window`: V_E, where they first lose their stability on the "
            "branch born at D, minus V_D). The least squares asked it under "
            f"{window['value']:g} m/s beside the nine numbers "
            "(`bogie calibrate --spec calibrations/gao2012-asymmetric-window.json --workers 2`"
            f", its log `{WINDOW_LOG.relative_to(ROOT)}`): {evaluations} evaluations, "
            f"{result['message'].rstrip('.')}, the window {window['computed']:.3f} m/s. It "
            "cannot narrow "
            "it: which special point first ends the stable cycles jumps (a grazing or the "
            "period doubling just after it; its evaluations' windows lie between "
            f"{min(widths):.3f} and {max(widths):.3f} m/s), so the finite-difference steps "
            "do not see a slope. "
            "Along the combinations the nine numbers leave unidentified the window changes "
            "widely ([validation/unidentified-map-gao2012-subcritical-d-weighted"
            "-window.md](validation/unidentified-map-gao2012-subcritical-d-weighted-window.md))"
            ". A descent along them against its gradient ("
            f"[{NARROW_REPORT}]({NARROW_REPORT}"
            f"), the bogie in `{NARROWED.relative_to(ROOT)}`) narrowed it to "
            + ends(at["narrowed"])
            + ", with V_A, V_C and V_D within their tolerances; its section 9 values are "
            "listed above (`gao2012, window narrowed`) and its motion in the column of that "
            "name of the checks: a narrower window alone does not give the paper's motion, "
            "the chaos that coexists below D (symmetric or asymmetric) still catches the "
            "paper's 12 mm start at 124 m/s, and D stays supercritical.",
            "",
            "An evolution strategy along the same combinations, scored by the checks below "
            "(`scripts/search_above_d.py`), counts how often each of the paper's attractors "
            "appears among its candidates within the tolerances of V_A, V_C and V_D: from "
            f"gao2012 ([{SEARCHES[0]}]({SEARCHES[0]})) and from the narrowed bogie "
            f"([{SEARCHES[1]}]({SEARCHES[1]})). Near gao2012 the symmetric cycles the paper "
            "has below D are there and its chaos above D is not; near the narrowed bogie "
            "the chaos above D appears in some candidates, and the chaos coexisting below D "
            "catches the 12 mm start in every one: no candidate of either has both.",
        ]
    )


def section_tables(tables: dict[str, tuple[str, int, int]]) -> list[str]:
    """The section 9 table of each preset compared, with a heading saying how many values it
    reproduces."""
    lines = []
    for name, (table, met, total) in tables.items():
        lines += [
            f"## Section 9 with `{name}` ({ROLES.get(name, 'compared')}): {met} of "
            f"{total} within tolerance",
            "",
            table,
            "",
        ]
    return lines


def report(
    gao: presets.Preset,
    tables: dict[str, tuple[str, int, int]],
    tree: dict[str, Any],
    wide: SweepResult,
    near_d: SweepResult,
    at_125: dict[str, Any],
    above: list[dict[str, Any]],
    robust: str,
    checks: str,
    fine: SweepResult,
    findings: dict[str, Any],
    push: str,
    window: str,
) -> str:
    fit = gao.fit or {}
    _, met, total = tables["gao2012"]
    ref_met = tables["reference"][1]
    missed = [
        t
        for t in fit.get("targets", [])
        if t["quantity"] not in ("hopf_type", "branch_point_kind") and abs(t["residual"]) > 1
    ]
    lines = [
        "# Validation: the paper's bogie, fitted and checked",
        "",
        f"Regenerated by `{COMMAND}` from computed results (about 25 minutes on two cores "
        "from scratch; they are kept in `.cache/validation/`, delete it to recompute "
        "everything). The published numbers are "
        "those of Gao, Li & Yue (2012) in `docs/model.md` section 9, as the targets of "
        "`calibrations/gao2012.json`; each is asked to match within a tolerance (the inverse "
        "of its weight in the calibration). They are the fit's own targets: matching them "
        "shows the fit worked, not that the model predicts the paper. What the fit was not "
        "fitted to, the motion above D, is checked apart.",
        "",
        *section_tables(tables),
        "## The fit",
        "",
        f"`{fit.get('command', '?')}` fitted {len(fit.get('request', {}).get('unknowns', []))} "
        f"unknowns of `gao2012` (the paper's printed values kept as printed), form "
        f"`{fit.get('form')}` (the costs of the forms fitted: {fit.get('forms')}): "
        f"{fit.get('evaluations')} evaluations, {fit.get('wall_time_s')} s on "
        f"{fit.get('workers')} workers; {fit.get('message')}; cost {fit.get('cost', 0):.4g} "
        "(a residual of 1 is a value at its tolerance).",
        "",
        "| parameter | value | source | note |",
        "|---|---|---|---|",
    ]
    for name, value in gao.params.model_dump().items():
        lines.append(f"| {name} | {value:.6g} | {gao.sources[name]} | {gao.notes.get(name, '')} |")
    free = fit.get("unidentified", [])
    lines += [
        "",
        f"Singular values of the weighted sensitivities: "
        f"{', '.join(f'{v:.3g}' for v in fit.get('singular_values', []))}. "
        f"{len(free)} parameter combinations are not identified by the targets "
        "(more unknowns than targets): the prior holds them at the reference values.",
        "",
        near_bounds_text(gao),
    ]
    lines += [
        "",
        "## Checks it was not fitted to: the motion above D",
        "",
        "The paper's narrative of section 9 as calibration targets of the motion "
        "(`bogie/studies/motion_targets.py`), computed for each preset (12 mm start; paths in "
        "steps of 0.1 m/s, 30 s transient and 30 s recorded per speed; the exponents from two "
        "initial states, 50 s transient, 300 s averaged). An exponent agrees within 30 % "
        "(at least 0.01 1/s) or its spread, where its two initial states agree that closely; "
        "a speed within 0.05 m/s.",
        "",
        checks,
        "",
        "Along the 23 parameter combinations the nine numbers leave unidentified around "
        "`gao2012-v1` (93 points, "
        "steps of ±0.1 and ±0.2 in ln p), wherever D stays within 5 m/s of 125 m/s (46 "
        "points) it is supercritical (curvature +0.16 to +10 per mm^2) and the motion above "
        "it periodic (symmetric irregular at one point, asymmetric irregular nowhere); "
        "elsewhere D moves below 100 m/s (the symmetry-breaking window near 84.6 m/s opens): "
        "[validation/unidentified-map.md](validation/unidentified-map.md). A staged search "
        "around `gao2012-v1` (`bogie calibrate --spec calibrations/gao2012-above-d.json "
        "--workers 2`: differential evolution over its values x0.8 to x1.25, 450 candidates "
        "in 60 minutes on two workers, the motion targets computed only near the nine "
        "numbers) found no subcritical D near them: every D between 120 and 130 m/s was "
        "supercritical, the least curvature +0.010 per mm^2 at V_D = 127.2 m/s, far from the "
        "other numbers; subcritical D appeared only at 80-89 m/s.",
        "",
        "### Toward a subcritical D: the least squares along its curvature",
        "",
        "The calibration asked for a subcritical D beside the nine numbers and the symmetry "
        "margin, from `gao2012` (`bogie calibrate --spec calibrations/gao2012-subcritical-d"
        ".json --resume calibrations/logs/gao2012-subcritical-d.jsonl --workers 2`: weight "
        "0.1, 291 evaluations; continued from its end for 221 evaluations, not kept, to a "
        "curvature of +0.063; then `calibrations/gao2012-subcritical-d-weighted.json`, "
        "weight 1, 221 evaluations, its log beside the first). The curvature fell from +0.29 "
        "to +0.035 per mm^2 and the least squares converged there (`xtol`) with the nine "
        "numbers within their tolerances: in this neighbourhood D stays supercritical. The "
        "motion above D changed on the way (column `gao2012, D pushed` of the checks above: "
        "its end): from a curvature of about +0.10 a symmetric irregular attractor coexists "
        "with the stable symmetric cycles below D and catches the paper's 12 mm start at "
        "124 m/s; the path through the symmetric cycles still leaves D on asymmetric cycles. "
        "Each point that lowered the cost (a miss of 1 is a value at its tolerance):",
        "",
        push,
        "",
        "Around its end, the motion along the combinations the nine numbers leave "
        "unidentified, on up paths from 12 mm at 115 m/s (inside the irregular attractor's "
        "reach): [validation/unidentified-map-gao2012-subcritical-d-weighted-from-115.md]"
        "(validation/unidentified-map-gao2012-subcritical-d-weighted-from-115.md), and from "
        "100 m/s (through the stable symmetric cycles): "
        "[validation/unidentified-map-gao2012-subcritical-d-weighted-from-100.md]"
        "(validation/unidentified-map-gao2012-subcritical-d-weighted-from-100.md).",
        "",
        window,
        "",
        f"### The motion from {ABOVE_D[0]:g} to {ABOVE_D[1]:g} m/s",
        "",
        "The paper (`docs/model.md` section 9): above V_D asymmetric chaotic motion entered "
        "through a blue-sky catastrophe, with hysteresis between up and down sweeps, periodic "
        "windows, period-doubling cascades, and symmetric chaos again near the top of its "
        "range (124.5 to 157 m/s). `gao2012`, swept both ways in steps of "
        f"{ABOVE_D[2]:g} m/s from a 12 mm start (30 s transient, 30 s recorded per speed, "
        "each speed starting from the state the last one left): every change of the motion's "
        "kind, period and symmetry, in the order each sweep meets them.",
        "",
        "![above D](validation/fig10-above-d.png)",
        "",
        motion_table(fine),
    ]
    lines += ["", "## Robustness", "", robust]
    hopf = tree["hopf"]
    specials = "\n".join(
        f"- {r['label']} ({r['kind']}, branch {r['branch']}): {r['speed']:.6f} m/s, period "
        f"{r['period']:.5f} s, max abs yw1 {r['max_abs_yw1'] * 1e3:.4f} mm"
        for r in tree["special_points"]
    )
    lines += [
        "",
        "## The paper's figures redone with `gao2012`",
        "",
        "### Fig. 3: the continuation diagram with A, C, D",
        "",
        "![continuation](validation/fig03-continuation.png)",
        "",
        f"A: {hopf['value']:.6f} m/s, {hopf['frequency_hz']:.5f} Hz, {hopf['hopf_type']} "
        f"({hopf['hopf_test']}). The special points of the tree:",
        "",
        specials,
        "",
        "### Fig. 4: the root locus",
        "",
        "![root locus](validation/fig04-root-locus.png)",
        "",
        "### Figs. 5-6: the cycles near C",
        "",
        "![cycles near C](validation/fig05-06-cycles-near-c.png)",
        "",
        f"### Figs. 7-10: Σ1, R(Σ2) and the resultant diagram, up and down, "
        f"{SWEEP[0]:g}-{SWEEP[1]:g} m/s",
        "",
        "![Σ1 and Σ2](validation/fig07-08-sections.png)",
        "",
        "![resultant diagrams](validation/fig09-10-resultant.png)",
        "",
        f"Step {SWEEP[2]:g} m/s, warm-started, 10 s transient and 20 s recorded per speed. "
        "Where the classification changes:",
        "",
        transitions_text(wide),
        "",
        "### Fig. 11: the cycle and its spectrum at 125 m/s",
        "",
        "![125 m/s](validation/fig11-analysis-125.png)",
        "",
        f"On the up sweep: {at_125['label']}; base frequency {at_125['base_frequency']:.4f} "
        f"Hz (paper 3.896 Hz), harmonics {at_125['harmonics']} (paper: 3 f0, 5 f0); Lyapunov "
        f"exponents {', '.join(f'{x:+.3f}' for x in at_125['lyapunov'])} 1/s.",
        "",
        f"### Fig. 12: the hysteresis at D, {AROUND_D[0]:g}-{AROUND_D[1]:g} m/s",
        "",
        "![hysteresis at D](validation/fig12-hysteresis-d.png)",
        "",
        transitions_text(near_d),
        "",
        "### Figs. 13-22: above D",
        "",
        "Each from the state the sweep left at that speed: 20 s transient, 100 s analysed; "
        "the three largest Lyapunov exponents (Benettin, QR every 0.5 s) with their spread, "
        "and the largest from two nearby trajectories as a check.",
        "",
        "| sweep | speed [m/s] | motion | base frequency [Hz] | Lyapunov exponents [1/s] | "
        "check | figure |",
        "|---|---|---|---|---|---|---|",
    ]
    for a in above:
        exponents = ", ".join(
            f"{x:+.3f}±{e:.3f}"
            for x, e in zip(a["lyapunov"] or [], a["lyapunov_error"] or [], strict=False)
        )
        check = f"{a['lyapunov_check'][0]:+.3f}" if a["lyapunov_check"] else ""
        base = f"{a['base_frequency']:.4g}" if a["base_frequency"] else ""
        lines.append(
            f"| {a['direction']} | {a['speed']:g} | {a['label']} | {base} | "
            f"{exponents} | {check} | [figure](validation/{a['picture']}) |"
        )
    lines += [
        "",
        "## What is reproduced, what is not, and why",
        "",
        conclusions(met, total, missed, ref_met, near_d, fine, above, findings),
    ]
    return "\n".join(lines) + "\n"


CONCLUSIONS = """\
- **Section 9: fitted.** `gao2012` matches {met} of the {total} published values within
  their tolerances (`reference`: {ref_met}); not within them: {missed}. They were the fit's
  targets: this says the fit worked. The bifurcation
  structure the numbers describe is the paper's: a subcritical Hopf point A, unstable cycles
  growing as the speed falls to the fold C where the wheelset just touches its flange, stable
  symmetric hunting up to D, where a symmetry-breaking point ends it.
- **The fit is one bogie among many.** Nine numbers fix 25 unknowns: the weighted sensitivities
  have nine singular values, the rest of the parameter space is held by the prior (the pull
  toward the reference values). The paper's own masses and stiffnesses cannot be recovered
  from its results; the preset shows that a plausible passenger bogie under the paper's
  equations has the paper's bifurcation values. The model forms fitted, with their costs (the
  lowest is the preset's): {forms}.
- **Robust.** {robust}
- **D: {criticality}.** The up sweep breaks the symmetry at {up} m/s, the down sweep restores
  it at {down} m/s ({width:.2f} m/s apart, with steps of {step:g} m/s); the paper has a
  subcritical D, the symmetric attractor vanishing at once into asymmetric chaos, with
  hysteresis down to 124.373 m/s. {d_verdict}
- **Above D (up sweep, steps of {fine_step:g} m/s):** {spans}. Chaos with a positive largest
  Lyapunov exponent (confirmed by two nearby trajectories, at the speeds analysed): {chaos}.
- **Hysteresis above D.** The up and down sweeps from 115 to 160 m/s follow different motions
  at {differ} of their {speeds} speeds{differ_range}: {hysteresis_verdict}
- **The paper's motion above D: searched for, not found.** Some 2 200 bogies were evaluated
  for it, each scored against the nine numbers first: a differential evolution over x0.8 to
  x1.25 of `gao2012-v1` (450 candidates); least squares toward a subcritical D (293 and 223
  evaluations in the logs kept, 221 more not kept) and toward a narrow asymmetric window (116
  kept, 161 in a first run stopped); maps along the 23 combinations the nine numbers leave
  unidentified (93 + 3 x 73 points); a descent along them narrowing the window (191 points); an
  evolution strategy scored by the paper's attractors (161 + 67 candidates). The best reached,
  `gao2012, window narrowed`, has V_A, V_C and V_D within their tolerances and the stable
  asymmetric cycles born at D ending 0.223 m/s above it, but D is still supercritical
  (+0.0293 per mm^2) and a chaos coexisting below D catches the paper's 12 mm start. Why it
  fails: every D near the nine numbers is supercritical (the least curvature found +0.010 per
  mm^2, at V_D = 127.2 m/s), a subcritical D appears only at 80 to 89 m/s, and the paper's
  symmetric cycles below D and its chaos above D each appear in some candidates, never both
  in one (the search reports above).
"""


def conclusions(
    met: int,
    total: int,
    missed: list[dict[str, Any]],
    ref_met: int,
    near_d: SweepResult,
    fine: SweepResult,
    above: list[dict[str, Any]],
    findings: dict[str, Any],
) -> str:
    """The verdict (:data:`CONCLUSIONS`) with the computed results filled in; ``findings``:
    the forms' costs, each preset's robustness (kept, cases), the checks of gao2012."""
    changes = near_d.transitions()
    up = next((t.after for t in changes.get("up", []) if t.label == "symmetry breaking"), None)
    down = next((t.after for t in changes.get("down", []) if t.label == "symmetry restoring"), None)
    positive = [a for a in above if a["lyapunov_check"] and a["lyapunov_check"][0] > 0.1]
    chaotic = [a for a in positive if a["label"].startswith("irregular")]
    unsettled = [a for a in positive if a not in chaotic]
    checks = findings["checks"]
    subcritical = checks["branch_point_criticality"] == "subcritical"
    labels = {
        d: {r.value: r.classification.label for r in fine.direction(d)} for d in ("up", "down")
    }
    both = sorted(set(labels["up"]) & set(labels["down"]))
    differ = [v for v in both if labels["up"][v] != labels["down"][v]]
    robust = "; ".join(
        f"`{name}` keeps its structure under ±{ROBUST:.0%} on each fitted value "
        f"in {kept} of {cases} cases"
        for name, (kept, cases) in findings["robustness"].items()
    )
    return CONCLUSIONS.format(
        met=met,
        total=total,
        ref_met=ref_met,
        missed=", ".join(
            f"{t['key']} ({t['relative_error']:+.2%}, asked within {1 / t['weight']:.2%})"
            for t in missed
        )
        or "none",
        forms=", ".join(
            f"`{k}` {v:.4g}" if isinstance(v, float) else f"`{k}`: {v}"
            for k, v in (findings["forms"] or {}).items()
        ),
        robust=robust + " (asked: 90 %; the table above).",
        criticality="subcritical" if subcritical else "supercritical, no hysteresis",
        up=f"{up:g}" if up else "?",
        down=f"{down:g}" if down else "?",
        width=abs(up - down) if up and down else math.nan,
        step=AROUND_D[2],
        d_verdict="Reproduced in kind."
        if subcritical
        else (
            f"Not reproduced: the curvature of the asymmetric cycles born at D is "
            f"{checks['branch_point_curvature']:+.3g} per mm^2; the nine numbers, all at or "
            "below D, do not constrain it, and no fit so far has made it negative."
        ),
        fine_step=ABOVE_D[2],
        spans="; ".join(
            f"{a:g}-{b:g} m/s {label}"
            for a, b, label in fine.ranges("up")
            if a > (up or 125.0) - 1.0
        )
        or "none",
        chaos=(
            ", ".join(
                f"{a['speed']:g} m/s ({a['label']}, λ1 = {a['lyapunov'][0]:+.2f}, "
                f"check {a['lyapunov_check'][0]:+.2f} 1/s)"
                for a in chaotic
            )
            or "none"
        )
        + (
            ""
            if not unsettled
            else "; positive exponents where the motion settles on a "
            "periodic attractor within the analysis (a chaotic transient, not chaos): "
            + ", ".join(
                f"{a['speed']:g} m/s ({a['label']}, λ1 = {a['lyapunov'][0]:+.2f})"
                for a in unsettled
            )
        ),
        differ=len(differ),
        speeds=len(both),
        differ_range=f", between {differ[0]:g} and {differ[-1]:g} m/s" if differ else "",
        hysteresis_verdict="two attractors coexist there and the path decides which the bogie "
        "follows, as in the paper."
        if differ
        else "no hysteresis, unlike the paper.",
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=ROOT / "docs")
    args = parser.parse_args()
    pictures = args.out / "validation"
    pictures.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    targets = published_targets()
    gao = presets.describe("gao2012")
    params = gao.params
    # The presets compared: the fitted one, the first fit where it is shipped, the reference.
    compared = [n for n in ("gao2012", "gao2012-v1") if n in presets.names()]
    tables = {
        name: value_table(name, presets.get(name), targets) for name in [*compared, "reference"]
    }
    narrowed = BogieParams(**json.loads(NARROWED.read_text())["values"])
    tables["gao2012, window narrowed"] = value_table("window narrowed", narrowed, targets)

    tree = cached(f"{tag(params)}-continuation", lambda: continuation(params))
    save_png(branch_figure(tree), pictures / "fig03-continuation.png", height=900)
    save_png(root_locus_figure(tree), pictures / "fig04-root-locus.png", height=600)
    fold, branch_point = special(tree, "C"), special(tree, "D")
    assert fold is not None, "no C on the gao2012 branch"
    save_png(
        cycles_figure(tree, fold["value"] - 1.0, fold["value"] + 4.0),
        pictures / "fig05-06-cycles-near-c.png",
        height=650,
    )
    wide = as_result(
        params, cached(f"{tag(params)}-sweep", lambda: sweep_records(params, SWEEP, args.workers))
    )
    save_png(sections_figure(wide), pictures / "fig07-08-sections.png")
    save_png(resultant_diagram(wide), pictures / "fig09-10-resultant.png")
    near_d = as_result(
        params,
        cached(f"{tag(params)}-sweep-d", lambda: sweep_records(params, AROUND_D, args.workers)),
    )
    save_png(resultant_diagram(near_d), pictures / "fig12-hysteresis-d.png")
    fine = as_result(
        params,
        cached(
            f"{tag(params)}-sweep-above-d",
            lambda: sweep_records(params, ABOVE_D, args.workers, (30.0, 30.0), {"yw1": 0.012}),
        ),
    )
    save_png(resultant_diagram(fine), pictures / "fig10-above-d.png")
    at_125 = analysis_at(params, wide, 125.0, pictures / "fig11-analysis-125.png")
    d_speed = branch_point["value"] if branch_point else 125.0
    above = [
        analysis_at(params, wide, v, pictures / f"fig13-22-analysis-up-{v:g}.png")
        for v in [*speeds_above_d(wide, d_speed), SWEEP[1] - 1.0]
    ]
    # Hysteresis: what the down sweep follows where the up sweep is periodic above D.
    above += [
        analysis_at(params, wide, v, pictures / f"fig13-22-analysis-down-{v:g}.png", "down")
        for v in (130.0, 125.0)
    ]
    robust: list[str] = []
    checks_found: dict[str, dict[str, Any]] = {}
    kept: dict[str, tuple[int, int]] = {}
    margin = margin_text(tree, fold["value"], branch_point["value"]) if branch_point else ""
    for name in compared:
        preset = presets.describe(name)
        fitted = [u["name"] for u in (preset.fit or {}).get("request", {}).get("unknowns", [])]
        p = preset.params
        rows = cached(f"{tag(p)}-robustness", partial(robustness, p, fitted, args.workers))
        robust.append(robustness_text(rows, name, table=name == "gao2012"))
        if name == "gao2012":
            robust.append(margin + "\n")
        kept[name] = kept_cases(rows)
        checks_found[name] = cached(f"{tag(p)}-motion-checks", partial(motion_checks, p))
    points = push_points()
    pushed = points[-1]["params"]  # where the least squares toward a subcritical D ended
    checks_found["gao2012, D pushed"] = cached(
        f"{tag(pushed)}-motion-checks", partial(motion_checks, pushed)
    )
    motions = cached(
        "push-"
        + hashlib.sha256("".join(tag(p["params"]) for p in points).encode()).hexdigest()[:10],
        lambda: pooled(push_motion, [p["params"] for p in points], args.workers),
    )
    push = push_text(points, motions)
    checks_found["gao2012, window narrowed"] = cached(
        f"{tag(narrowed)}-motion-checks", partial(motion_checks, narrowed)
    )
    window = window_text(pushed, narrowed)
    checks = checks_text(checks_found)
    findings = {
        "forms": (gao.fit or {}).get("forms"),
        "robustness": kept,
        "checks": checks_found["gao2012"],
    }
    text = report(
        gao,
        tables,
        tree,
        wide,
        near_d,
        at_125,
        above,
        "\n".join(robust),
        checks,
        fine,
        findings,
        push,
        window,
    )
    (args.out / "validation.md").write_text(text, encoding="utf-8")
    print(
        f"wrote {args.out / 'validation.md'} and {pictures}/ in "
        f"{time.perf_counter() - started:.0f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
