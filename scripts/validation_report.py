"""Regenerate the validation report ``docs/validation.md`` and its figures
``docs/validation/*.png``: every published number of Gao, Li & Yue (2012) (spec section 9)
beside the one computed with the ``gao2012`` preset and with ``reference``, and the paper's
figures redone with ``gao2012`` (continuation, root locus, cycles near C, up and down sweeps
with their resultant diagrams, the cycle and spectrum at 125 m/s, the hysteresis at D, and
the motion above D: phase portraits, sections, spectra and Lyapunov exponents where the
diagram changes).

    .venv/bin/python scripts/validation_report.py --workers 2

The computed results are kept in ``.cache/validation/`` (delete it to recompute everything);
the pictures are drawn by Debian's chromium (``apt-get install chromium``). About 30 minutes
on two cores from scratch.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bogie.model import presets
from bogie.model.params import BogieParams
from bogie.studies.analyze import analyze
from bogie.studies.branches import continuation_document, tree_records
from bogie.studies.calibrate import QUANTITIES, Request, Target, model_quantities
from bogie.studies.continuation import branch_settings, start_from_hopf
from bogie.studies.figures import (
    analysis_figure,
    branch_figure,
    cycles_figure,
    resultant_diagram,
    root_locus_figure,
    save_png,
)
from bogie.studies.stationary import hopf_point, hopf_record, stationary_records
from bogie.studies.sweep import SweepResult, record_from_dict, record_to_dict, sweep

ROOT = Path(__file__).resolve().parent.parent
CACHE = ROOT / ".cache" / "validation"
REQUEST = ROOT / "calibrations" / "gao2012.json"
COMMAND = "python scripts/validation_report.py --workers 2"
# The paper's speed ranges: the continuation, the sweeps (up to the top of its range above D),
# the window around D.
CONTINUATION = (40.0, 160.0, 1200)
SWEEP = (60.0, 160.0, 0.1)
AROUND_D = (120.0, 132.0, 0.02)
KEEP = ("yt", "yw1")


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
    """Section 9's values, as the calibration of gao2012 asks for them."""
    request = Request.from_dict(json.loads(REQUEST.read_text(encoding="utf-8")))
    return list(request.targets)


def tolerance(target: Target) -> float | None:
    """The relative tolerance the value is asked to match within (1 / its weight)."""
    return None if isinstance(target.value, str) else 1.0 / target.weight


def value_table(name: str, params: BogieParams, targets: list[Target]) -> tuple[str, int, int]:
    """The markdown table of section 9 for one preset, and how many values it reproduces."""
    found = cached(f"{name}-quantities", lambda: model_quantities(params, targets))
    lines = ["| quantity | paper | computed | relative error | asked within | reproduced |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    met = 0
    for target in targets:
        computed = found[target.key]
        unit = QUANTITIES[target.quantity].unit
        if isinstance(target.value, str):
            ok = computed == target.value
            lines.append(f"| {target.key} | {target.value} | {computed} | | | "
                         f"{'yes' if ok else '**no**'} |")  # fmt: skip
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
    lines.append(f"\nThe Hopf pair is ±{hopf:.4f}i 1/s (paper: ±16.5807i); D is a "
                 f"{found['branch_point_kind'].replace('_', '-')} point.")  # fmt: skip
    return "\n".join(lines), met, len(targets)


def continuation(params: BogieParams) -> dict[str, Any]:
    low, high, points = CONTINUATION
    hopf = hopf_point(params, low, high)
    settings = branch_settings(low, high, points)
    records = [hopf_record(params, hopf), *stationary_records(params, low, high, 1.0)]
    records += tree_records(params, start_from_hopf(params, hopf=hopf, settings=settings),
                            settings, switch="D")  # fmt: skip
    settings_record = {"v_min": low, "v_max": high, "max_points": points, "switch": "D"}
    return continuation_document(settings_record, records, params)


def sweep_records(params: BogieParams, span: tuple[float, float, float],
                  workers: int) -> list[dict[str, Any]]:  # fmt: skip
    low, high, step = span
    return [record_to_dict(r, KEEP) for r in sweep(
        params, low, high, step, direction="both", transient=10.0, record=20.0, keep=KEEP,
        workers=workers)]  # fmt: skip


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


def analysis_at(params: BogieParams, speed: float, picture: Path) -> dict[str, Any]:
    """The attractor at ``speed`` (from yw1 = 12 mm): its figure (phase portrait, time series,
    sections, spectrum, Lyapunov exponents) drawn to ``picture``, and a summary (cached)."""

    def compute() -> dict[str, Any]:
        analysis = analyze(params, speed, transient=40.0, record=40.0, lyapunov=3,
                           lyapunov_check=True)  # fmt: skip
        save_png(analysis_figure(analysis), picture, height=1000)
        spectrum = analysis.spectrum
        return {
            "speed": speed, "label": analysis.record.classification.label,
            "symmetric": analysis.record.classification.symmetric,
            "amplitude_yt": float(analysis.to_dict()["amplitude"]["yt"]),
            "base_frequency": None if spectrum is None else spectrum.base_frequency,
            "harmonics": [] if spectrum is None else list(spectrum.harmonics),
            "broadband": None if spectrum is None else spectrum.broadband,
            "lyapunov": None if analysis.lyapunov is None
            else analysis.lyapunov.exponents.tolist(),
            "picture": picture.name,
        }  # fmt: skip

    if not picture.exists():
        (CACHE / f"gao2012-analysis-{speed:g}.json").unlink(missing_ok=True)
    return dict(cached(f"gao2012-analysis-{speed:g}", compute))


def special(tree: dict[str, Any], label: str) -> dict[str, Any] | None:
    return next((p for p in tree["branch_periodic"]
                 if p["special"] and p["special"]["label"] == label), None)  # fmt: skip


def transitions_text(result: SweepResult) -> str:
    lines = []
    for direction, found in result.transitions().items():
        for t in found:
            lines.append(f"- {direction}: {t.before:g} -> {t.after:g} m/s: {t.label}")
    return "\n".join(lines) or "- none"


def report(gao: presets.Preset, tables: dict[str, tuple[str, int, int]], tree: dict[str, Any],
           wide: SweepResult, near_d: SweepResult, at_125: dict[str, Any],
           above: list[dict[str, Any]], seconds: float) -> str:  # fmt: skip
    fit = gao.fit or {}
    table, met, total = tables["gao2012"]
    ref_table, ref_met, _ = tables["reference"]
    missed = [t for t in fit.get("targets", []) if t["quantity"] not in ("hopf_type",
              "branch_point_kind") and abs(t["residual"]) > 1]  # fmt: skip
    lines = [
        "# Validation: the paper's bogie reproduced",
        "",
        f"Regenerated by `{COMMAND}` from computed results ({seconds:.0f} s with the cache of "
        "`.cache/validation/`; delete it to recompute everything). The published numbers are "
        "those of Gao, Li & Yue (2012) in `shared/spec/model.md` section 9, as the targets of "
        "`calibrations/gao2012.json`; each is asked to match within a tolerance (the inverse "
        "of its weight in the calibration).",
        "",
        f"## Section 9 with `gao2012`: {met} of {total} reproduced",
        "",
        table,
        "",
        f"## Section 9 with `reference`: {ref_met} of {total} reproduced",
        "",
        ref_table,
        "",
        "## The fit",
        "",
        f"`{fit.get('command', '?')}` fitted {len(fit.get('request', {}).get('unknowns', []))} "
        f"unknowns of `gao2012` (the paper's printed values kept as printed), form "
        f"`{fit.get('form')}` (costs of the two forms: {fit.get('forms')}): "
        f"{fit.get('evaluations')} evaluations, {fit.get('wall_time_s')} s on "
        f"{fit.get('workers')} workers; {fit.get('message')}; cost {fit.get('cost', 0):.4g} "
        "(a residual of 1 is a value at its tolerance).",
        "",
        "| parameter | value | source | note |",
        "|---|---|---|---|",
    ]
    for name, value in gao.params.model_dump().items():
        lines.append(f"| {name} | {value:.6g} | {gao.sources[name]} | "
                     f"{gao.notes.get(name, '')} |")  # fmt: skip
    free = fit.get("unidentified", [])
    lines += [
        "",
        f"Singular values of the weighted sensitivities: "
        f"{', '.join(f'{v:.3g}' for v in fit.get('singular_values', []))}. "
        f"{len(free)} parameter combinations are not identified by the targets "
        "(more unknowns than targets): the prior holds them at the reference values.",
    ]
    hopf = tree["hopf"]
    specials = "\n".join(
        f"- {r['label']} ({r['kind']}, branch {r['branch']}): {r['speed']:.6f} m/s, period "
        f"{r['period']:.5f} s, max abs yw1 {r['max_abs_yw1'] * 1e3:.4f} mm"
        for r in tree["special_points"])  # fmt: skip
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
        "![sweeps](validation/fig07-10-sweeps.png)",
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
        f"{at_125['label']}; base frequency {at_125['base_frequency']} Hz (paper 3.896 Hz), "
        f"harmonics {at_125['harmonics']}; Lyapunov exponents {at_125['lyapunov']}.",
        "",
        f"### Fig. 12: the hysteresis at D, {AROUND_D[0]:g}-{AROUND_D[1]:g} m/s",
        "",
        "![hysteresis at D](validation/fig12-hysteresis-d.png)",
        "",
        transitions_text(near_d),
        "",
        "### Figs. 13-22: above D",
        "",
        "| speed [m/s] | motion | symmetric | base frequency [Hz] | Lyapunov exponents | figure |",
        "|---|---|---|---|---|---|",
    ]
    for a in above:
        exponents = ", ".join(f"{x:+.3f}" for x in a["lyapunov"] or [])
        base = f"{a['base_frequency']:.4g}" if a["base_frequency"] else ""
        lines.append(f"| {a['speed']:g} | {a['label']} | {a['symmetric']} | {base} | "
                     f"{exponents} | ![{a['speed']:g}](validation/{a['picture']}) |")  # fmt: skip
    lines += ["", "## What is reproduced, what is not, and why", "", CONCLUSIONS.format(
        met=met, total=total, missed=", ".join(
            f"{t['key']} ({t['relative_error']:+.2%}, asked within {1 / t['weight']:.2%})"
            for t in missed) or "none",
        ref_met=ref_met)]  # fmt: skip
    return "\n".join(lines) + "\n"


CONCLUSIONS = """\
- `gao2012` reproduces {met} of the {total} published values within their tolerances (the
  reference bogie {ref_met}); not within them: {missed}.
"""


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
    tables = {name: value_table(name, p, targets) for name, p in
              (("gao2012", params), ("reference", presets.get("reference")))}  # fmt: skip

    tree = cached("gao2012-continuation", lambda: continuation(params))
    save_png(branch_figure(tree), pictures / "fig03-continuation.png", height=900)
    save_png(root_locus_figure(tree), pictures / "fig04-root-locus.png", height=600)
    fold, branch_point = special(tree, "C"), special(tree, "D")
    assert fold is not None, "no C on the gao2012 branch"
    save_png(cycles_figure(tree, fold["value"] - 1.0, fold["value"] + 4.0),
             pictures / "fig05-06-cycles-near-c.png", height=650)  # fmt: skip
    wide = as_result(
        params, cached("gao2012-sweep", lambda: sweep_records(params, SWEEP, args.workers))
    )
    save_png(resultant_diagram(wide), pictures / "fig07-10-sweeps.png")
    near_d = as_result(
        params, cached("gao2012-sweep-d", lambda: sweep_records(params, AROUND_D, args.workers))
    )
    save_png(resultant_diagram(near_d), pictures / "fig12-hysteresis-d.png")
    at_125 = analysis_at(params, 125.0, pictures / "fig11-analysis-125.png")
    d_speed = branch_point["value"] if branch_point else 125.0
    above = [analysis_at(params, v, pictures / f"fig13-22-analysis-{v:g}.png")
             for v in speeds_above_d(wide, d_speed)]  # fmt: skip
    text = report(gao, tables, tree, wide, near_d, at_125, above, time.perf_counter() - started)
    (args.out / "validation.md").write_text(text, encoding="utf-8")
    print(f"wrote {args.out / 'validation.md'} and {pictures}/ in "
          f"{time.perf_counter() - started:.0f} s")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
