"""The conventions every figure of the project follows, declared once: the core's Plotly
figures (``bogie.studies.figures``: the CLI's ``--html``, the docs) and the dashboard's
(``frontend/views.js``) read them from here. The dashboard's copy, ``frontend/figure_style.js``,
is generated from this module (``python -m bogie.studies.figure_style >
frontend/figure_style.js``; a test checks that it is current).

- Axis numbers: one format on every axis, linear and logarithmic: powers of ten written as
  powers (``10⁻⁵``), never SI prefixes (Plotly's default writes ``100µ``, ``1p`` on a log axis
  and ``1.5M`` on a linear one).
- Section maps (Poincaré maps, the resultant and Σ diagrams): an axis spans at least
  ``MIN_SPAN_FRACTION`` of the attractor's amplitude on that component, and at least
  ``MIN_SPAN_FLOOR``; a period-1 cycle's points coincide to 1e-9 and an autoscaled axis would
  show that spread (every tick the same number).
- Spectra: the frequency axis spans ``SPECTRUM_RANGE`` [Hz]; the title names the dominant
  frequency (the highest peak); only a line spectrum's harmonics are labelled (``"f0"``,
  ``"3f0"``, at most ``MAX_LABELS``), the strongest first, each at least ``LABEL_SPACING`` of
  the axis from those placed before it (:func:`spectrum_labels`), so that no two collide.
- Continuation trees: each branch in the colour of how it was born (``BRANCH_COLOURS``: the
  first from the Hopf point, asymmetric from a symmetry breaking, its mirror image, doubled
  from a period doubling), any other in ``OTHER_BRANCH_COLOUR``.
- A sweep under a continuation (view 12): in one of ``OVERLAY_MEASURES``, the branches in
  ``OVERLAY_BRANCH_COLOUR`` (stable solid, unstable dashed) over the sweep's colours.
- Attractor maps (view 14): above, the resultant diagram of the attractors found (each one's
  points on Σ1 and R(Σ2) in the two colours of an up sweep, ``COLOURS``); under it, their
  basin fractions, each attractor in the colour of its name's place in ``ATTRACTOR_COLOURS``
  (in the order the names were given, round again after the last); each attractor's markers in
  both panels of the symbol at that place in ``ATTRACTOR_SYMBOLS``; the unresolved share in
  ``OTHER_BRANCH_COLOUR``.
- Critical-speed maps (view 13): each kind of codimension-2 point marked on the curve it lies
  on as ``MAP_MARKERS`` says (its symbol, its label and the label's place, its legend's name);
  a label by kind is the kind's word there (for a point where another multiplier of a curve's
  cycle crosses the unit circle its name in the field, ``CROSSING_NAMES``: fold-pitchfork,
  fold-flip, ...), else the kind with hyphens (:func:`marker_label`).
- Sweeps: a marker between two neighbouring speeds whose motion differs, named by the
  classifier's words for the change (``CHANGES``).
- Exports: PNG pictures of ``EXPORT["width"]`` x ``EXPORT["height"]`` pixels, SVG of the same
  size in user units (vector), with the text at ``EXPORT["font_size"]`` px.

Importing this module imports no plotting library (nor numba).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from typing import Any

from bogie.dynamics.classify import (
    AMPLITUDE_CHANGE,
    AMPLITUDE_JUMP,
    KIND_CHANGES,
    PERIOD_CHANGES,
    SYMMETRY_CHANGES,
)

# Every axis: numbers as Plotly formats them, exponents as powers of ten.
AXIS_NUMBERS: dict[str, str] = {"exponentformat": "power", "showexponent": "all"}

# Sigma1 points and R-images of Sigma2 points per sweep direction: two colours each.
COLOURS: dict[str, str] = {
    "up-1": "#1f77b4",
    "up-2": "#ff7f0e",
    "down-1": "#2ca02c",
    "down-2": "#d62728",
}

MIN_SPAN_FRACTION = 0.1  # of the attractor's amplitude on the axis's component
MIN_SPAN_FLOOR = 1e-3  # in the shown unit (mm, mrad): 1 um where the motion has died out

SPECTRUM_RANGE: list[float] = [0.0, 40.0]  # [Hz] the spectrum's frequency axis
MAX_LABELS = 6  # harmonic labels on a spectrum at most
# The least distance between two labels' frequencies, as a fraction of the frequency axis: a
# label of four characters ("11f0") is some 8 % of the dashboard's spectrum (40 Hz in 286 px).
LABEL_SPACING = 0.1

EXPORT: dict[str, int] = {"width": 1600, "height": 1000, "font_size": 18}
# View 12, a sweep under a continuation's branches: the measures it draws in (their axis
# titles), and the branches' one dark colour (their own would clash with the sweep's).
OVERLAY_MEASURES: dict[str, str] = {
    "yt": "yt on Σ1 [mm]",
    "yw1": "yw1 on Σ1 [mm]",
    "max_abs_yw1": "max |yw1| [mm]",
    "period": "period [s]",
}
OVERLAY_BRANCH_COLOUR = "#222"
# The continuation tree's branches by how they were born (bogie.dynamics.branching), and the
# colour of any other kind.
BRANCH_COLOURS: dict[str, str] = {
    "first": "#1f77b4",
    "asymmetric": "#ff7f0e",
    "mirror": "#2ca02c",
    "doubled": "#9467bd",
}
OTHER_BRANCH_COLOUR = "#8c564b"
# The attractors of a map by the order of their names (Plotly's default colours).
ATTRACTOR_COLOURS: tuple[str, ...] = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#e377c2",
    "#bcbd22",
    "#17becf",
)
# And their marker symbols (Plotly's names), in both panels of view 14.
ATTRACTOR_SYMBOLS: tuple[str, ...] = (
    "circle",
    "square",
    "diamond",
    "triangle-up",
    "cross",
    "x",
    "star",
    "hexagon",
)
# The names in the field of the codimension-2 points where another multiplier of a curve's cycle
# crosses the unit circle (bogie.dynamics.point_curves.MultiplierCrossing's kinds).
CROSSING_NAMES: dict[str, str] = {
    "fold_symmetry_breaking": "fold-pitchfork",
    "fold_period_doubling": "fold-flip",
    "fold_neimark_sacker": "fold-Neimark-Sacker",
    "fold_fold": "1:1 resonance",
    "symmetry_breaking_neimark_sacker": "pitchfork-Neimark-Sacker",
    "period_doubling_neimark_sacker": "flip-Neimark-Sacker",
    "period_doubling_period_doubling": "1:2 resonance",
}
# The names of a critical-speed map's speeds, by curve (view 13: the grid's, and the continued
# curves', each of these with "(continued)"; a later grazing's curve is named with its order,
# V_G2, V_G3, ...).
SPEED_NAMES: dict[str, str] = {
    "hopf": "V_A",
    "fold": "V_C",
    "branch_point": "V_D",
    "grazing": "V_G",
}
# View 13's codimension-2 points, one entry per kind of record: its ``type``, the document's
# list of them (``document``), the field of the speed it lies at, its label (``label`` for all,
# or ``labels`` by the record's kind), the label's place, its marker's symbol and the legend's
# name. The core's figure and the dashboard's both draw from this table.
MAP_MARKERS: tuple[dict[str, Any], ...] = (
    {
        "type": "generalised_hopf",
        "document": "generalised_hopf",
        "speed": "hopf_speed",
        "label": "GH",
        "position": "top center",
        "symbol": "diamond",
        "name": "generalised Hopf",
    },
    {
        "type": "double_hopf",
        "document": "double_hopf",
        "speed": "hopf_speed",
        "labels": {"double_hopf": "HH", "zero_hopf": "ZH"},
        "position": "top center",
        "symbol": "square",
        "name": "double Hopf",
    },
    {
        "type": "curve_grazing",
        "document": "curve_grazings",
        "speed": "speed",
        "labels": {},
        "position": "bottom center",
        "symbol": "x",
        "name": "a curve meets a flange",
    },
    {
        "type": "cusp",
        "document": "cusps",
        "speed": "speed",
        "label": "cusp",
        "position": "bottom center",
        "symbol": "triangle-up",
        "name": "cusp of cycles",
    },
    {
        "type": "curve_turn",
        "document": "curve_turns",
        "speed": "speed",
        "label": "turn",
        "position": "bottom center",
        "symbol": "triangle-down",
        "name": "a curve turns back",
    },
    {
        "type": "curve_crossing",
        "document": "curve_crossings",
        "speed": "speed",
        "labels": CROSSING_NAMES,
        "position": "top center",
        "symbol": "star",
        "name": "another multiplier crosses",
    },
)
# The words that mark a change of the motion along a sweep (the classifier's: what its
# transitions are called), for the dashboard's markers of a sweep it streams.
CHANGES: dict[str, Any] = {
    "kind": KIND_CHANGES,
    "period": PERIOD_CHANGES,
    "symmetry": SYMMETRY_CHANGES,
    "amplitude": AMPLITUDE_CHANGE,
    "amplitude_jump": AMPLITUDE_JUMP,
}


def crossing_words(kind: str) -> str:
    """A crossing's name in the field (:data:`CROSSING_NAMES`), else its kind with hyphens."""
    return CROSSING_NAMES.get(kind, kind.replace("_", "-"))


def marker_label(marker: Mapping[str, Any], record: Mapping[str, Any]) -> str:
    """The label of a codimension-2 ``record`` marked as ``marker`` (one of
    :data:`MAP_MARKERS`) says: its fixed label, else its kind's word, else its kind with
    hyphens."""
    if "label" in marker:
        return str(marker["label"])
    kind = str(record["kind"])
    return str(marker["labels"].get(kind, kind.replace("_", "-")))


def minimum_span(amplitude: float | None) -> float:
    """The least span [shown unit] of a section map's axis for a component whose attractor
    reaches ``amplitude`` (largest ``|value|``, same unit; None or NaN: unknown)."""
    if amplitude is None or not math.isfinite(amplitude):
        return MIN_SPAN_FLOOR
    return max(MIN_SPAN_FRACTION * abs(amplitude), MIN_SPAN_FLOOR)


def section_axis_range(values: Iterable[float], amplitude: float | None) -> list[float] | None:
    """The range ``[low, high]`` of a section map's axis showing ``values``: centred on them
    and ``minimum_span(amplitude)`` wide where they spread less than that; None (autoscale)
    where they spread more, or where there are none."""
    finite = [float(v) for v in values if math.isfinite(v)]
    if not finite:
        return None
    low, high = min(finite), max(finite)
    span = minimum_span(amplitude)
    if high - low >= span:
        return None
    centre = 0.5 * (low + high)
    return [centre - 0.5 * span, centre + 0.5 * span]


def harmonic_text(order: int) -> str:
    """A harmonic's label: ``"f0"``, ``"3f0"``."""
    return "f0" if order == 1 else f"{order}f0"


def spectrum_labels(
    spectrum: Mapping[str, Any], frequency_range: list[float] = SPECTRUM_RANGE
) -> list[dict[str, Any]]:
    """The labels of a spectrum (``Spectrum.as_dict()``, the ``spectrum`` of a
    ``bogie.analysis`` document) on a frequency axis over ``frequency_range`` [Hz]: none on a
    broadband spectrum; else its peaks named by a harmonic order inside the range, the
    strongest first, each kept if at least ``LABEL_SPACING`` of the range from every label
    kept before it, ``MAX_LABELS`` at most. In order of frequency: ``{"frequency", "power",
    "text"}``."""
    if spectrum.get("broadband", True):
        return []
    low, high = frequency_range
    gap = LABEL_SPACING * (high - low)
    peaks = spectrum.get("peaks") or []
    harmonics = [p for p in peaks if p.get("harmonic") and low <= p["frequency"] <= high]
    kept: list[Mapping[str, Any]] = []
    for peak in sorted(harmonics, key=lambda p: -p["power"]):
        if len(kept) == MAX_LABELS:
            break
        if all(abs(peak["frequency"] - other["frequency"]) >= gap for other in kept):
            kept.append(peak)
    return [
        {"frequency": p["frequency"], "power": p["power"], "text": harmonic_text(p["harmonic"])}
        for p in sorted(kept, key=lambda p: p["frequency"])
    ]


def dominant_frequency(spectrum: Mapping[str, Any]) -> float | None:
    """The frequency [Hz] of a spectrum's highest peak: its ``dominant_frequency``, or in a
    document written before that entry, its strongest peak's (None: no peak)."""
    if spectrum.get("dominant_frequency") is not None:
        return float(spectrum["dominant_frequency"])
    peaks = spectrum.get("peaks") or []
    return float(max(peaks, key=lambda p: p["power"])["frequency"]) if peaks else None


def module_source() -> str:
    """``frontend/figure_style.js``: these conventions as an ES module for the dashboard."""
    constants = {
        "AXIS_NUMBERS": AXIS_NUMBERS,
        "COLOURS": COLOURS,
        "MIN_SPAN_FRACTION": MIN_SPAN_FRACTION,
        "MIN_SPAN_FLOOR": MIN_SPAN_FLOOR,
        "SPECTRUM_RANGE": SPECTRUM_RANGE,
        "MAX_LABELS": MAX_LABELS,
        "LABEL_SPACING": LABEL_SPACING,
        "EXPORT": EXPORT,
        "BRANCH_COLOURS": BRANCH_COLOURS,
        "OTHER_BRANCH_COLOUR": OTHER_BRANCH_COLOUR,
        "ATTRACTOR_COLOURS": ATTRACTOR_COLOURS,
        "ATTRACTOR_SYMBOLS": ATTRACTOR_SYMBOLS,
        "OVERLAY_MEASURES": OVERLAY_MEASURES,
        "OVERLAY_BRANCH_COLOUR": OVERLAY_BRANCH_COLOUR,
        "CHANGES": CHANGES,
        "CROSSING_NAMES": CROSSING_NAMES,
        "MAP_MARKERS": MAP_MARKERS,
        "SPEED_NAMES": SPEED_NAMES,
    }
    lines = [
        "// Generated by `python -m bogie.studies.figure_style > frontend/figure_style.js`",
        "// from bogie/studies/figure_style.py (its docstring says what each value means):",
        "// do not edit; tests/bogie/test_figures.py checks that it is current.",
        "",
    ]
    lines += [f"export const {name} = {json.dumps(value)};" for name, value in constants.items()]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(module_source(), end="")
