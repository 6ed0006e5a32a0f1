"""The figures' conventions (bogie.studies.figure_style): one number format on every axis, a
least span on the axes of section maps (a period-1 cycle's points coincide to 1e-9), and the
dashboard's copy of them current."""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import bogie
from bogie.studies import figure_style
from bogie.studies.analyze import AnalyzeOptions, analyze
from bogie.studies.figure_style import minimum_span, section_axis_range
from bogie.studies.figures import analysis_figure, resultant_diagram, sections_figure
from bogie.studies.sweep import SweepOptions, SweepResult, sweep

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = bogie.presets.get("reference")


def test_the_dashboards_copy_of_the_conventions_is_current() -> None:
    text = (ROOT / "frontend" / "figure_style.js").read_text(encoding="utf-8")
    assert text == figure_style.module_source()


def test_the_least_span_is_a_fraction_of_the_amplitude_with_a_floor() -> None:
    assert minimum_span(8.4) == pytest.approx(0.84)
    assert minimum_span(-8.4) == pytest.approx(0.84)
    for unknown in (None, math.nan, 0.0, 1e-9):
        assert minimum_span(unknown) == figure_style.MIN_SPAN_FLOOR
    # Coinciding points: centred, the least span wide.
    low, high = section_axis_range([8.44 + 1e-9, 8.44, 8.44 - 1e-9], 8.5) or [0.0, 0.0]
    assert high - low == pytest.approx(0.85) and 0.5 * (low + high) == pytest.approx(8.44)
    # Points spread wider than that: autoscaled.
    assert section_axis_range([1.0, 3.0], 3.0) is None
    assert section_axis_range([1.0, 1.2], 3.0) == pytest.approx([0.95, 1.25])
    assert section_axis_range([], 3.0) is None
    assert section_axis_range([math.nan, 2.0], None) == pytest.approx([1.9995, 2.0005])


def axes(figure: Any) -> dict[str, Any]:
    layout = figure.to_plotly_json()["layout"]
    return {name: axis for name, axis in layout.items() if name.startswith(("xaxis", "yaxis"))}


@pytest.fixture(scope="module")
def cycle() -> dict[str, Any]:
    # 95 m/s: the reference's symmetric period-1 hunting cycle.
    return analyze(REFERENCE, AnalyzeOptions(speed=95.0, transient=5.0, record=5.0)).to_dict()


def test_the_section_maps_of_a_period_1_cycle_span_at_least_the_least_span(
    cycle: dict[str, Any],
) -> None:
    assert cycle["classification"]["label"] == "periodic 1/1, symmetric"
    shown = axes(analysis_figure(cycle))
    # Row 2 of the figure: the maps on Sigma1 (axes 3) and Sigma2 (axes 4), (yt, yw1) in mm.
    for section, number in ((1, 3), (2, 4)):
        for letter, name in (("x", "yt"), ("y", "yw1")):
            values = [1e3 * v for v in cycle[f"sigma{section}"][name]]
            assert max(values) - min(values) < 1e-5  # the points coincide
            axis = shown[f"{letter}axis{number}"]
            low, high = axis["range"]
            assert axis["autorange"] is False
            assert high - low >= 0.1 * 1e3 * cycle["amplitude"][name] * (1 - 1e-12)
            assert low < min(values) <= max(values) < high


def test_every_axis_writes_powers_of_ten_the_same_way(cycle: dict[str, Any]) -> None:
    figure = analysis_figure(cycle)
    shown = axes(figure)
    assert len(shown) == 12
    for name, axis in shown.items():
        assert axis["exponentformat"] == "power" and axis["showexponent"] == "all", name
    assert shown["yaxis5"]["type"] == "log"  # the spectrum's PSD: powers, no SI prefixes


def test_the_resultant_diagram_of_cycles_spans_at_least_the_least_span() -> None:
    # Two speeds of the symmetric cycle: each speed's points coincide, and the two speeds'
    # differ by far less than the cycle's amplitude.
    result = SweepResult(REFERENCE)
    options = SweepOptions(
        v_start=95.0, v_end=95.5, dv=0.5, disturbance={"yw1": 0.012}, transient=5.0, record=3.0
    )
    for record in sweep(REFERENCE, options):
        result.add(record)
    peak = max(1e3 * r.amplitudes[0] for r in result.records)
    values = [1e3 * v for r in result.records for v in r.section1[:, 0]]
    assert max(values) - min(values) < 0.1 * peak
    for figure in (resultant_diagram(result), sections_figure(result)):
        for name, axis in axes(figure).items():
            assert axis["exponentformat"] == "power", name
            if name.startswith("yaxis"):
                low, high = axis["range"]
                assert high - low >= 0.1 * peak * (1 - 1e-12), name


def harmonic_peaks(f0: float, orders: range, broadband: bool = False) -> dict[str, Any]:
    """A spectrum's entry of a bogie.analysis document with lines at ``orders`` of ``f0``,
    the power falling with the order."""
    peaks = [{"frequency": n * f0, "power": 1.0 / n**2, "harmonic": n} for n in orders]
    entry = {"component": "yt", "peaks": peaks, "broadband": broadband, "base_frequency": f0}
    return {**entry, "dominant_frequency": f0}


def test_the_spectrum_labels_at_most_six_harmonics_a_tenth_of_the_axis_apart() -> None:
    assert figure_style.SPECTRUM_RANGE == [0.0, 40.0] and figure_style.LABEL_SPACING == 0.1
    # 25 harmonics of 0.772 Hz: the strongest first, each 4 Hz (6 orders) from the others.
    labels = figure_style.spectrum_labels(harmonic_peaks(0.772, range(1, 26)))
    assert [label["text"] for label in labels] == ["f0", "7f0", "13f0", "19f0", "25f0"]
    assert [label["frequency"] for label in labels] == [n * 0.772 for n in (1, 7, 13, 19, 25)]
    # Harmonics of 3 Hz: every other one, six at most.
    labels = figure_style.spectrum_labels(harmonic_peaks(3.0, range(1, 14)))
    assert [label["text"] for label in labels] == ["f0", "3f0", "5f0", "7f0", "9f0", "11f0"]
    # Odd harmonics of 3.9 Hz, 7.8 Hz apart: each one in the axis (9f0: 35.1 Hz, 11f0 beyond);
    # on a 100 Hz axis (10 Hz apart) every other one.
    odd = harmonic_peaks(3.9, range(1, 16, 2))
    shown = [label["text"] for label in figure_style.spectrum_labels(odd)]
    assert shown == ["f0", "3f0", "5f0", "7f0", "9f0"]
    assert figure_style.spectrum_labels(odd, [0.0, 100.0]) == [
        {"frequency": 3.9 * n, "power": 1.0 / n**2, "text": figure_style.harmonic_text(n)}
        for n in (1, 5, 9, 13)
    ]
    # A broadband spectrum: no labels, whatever its peaks say (a document of an older core).
    assert figure_style.spectrum_labels(harmonic_peaks(0.772, range(1, 26), True)) == []


def test_the_spectrum_title_names_the_dominant_frequency(cycle: dict[str, Any]) -> None:
    spectrum = cycle["spectrum"]
    figure = analysis_figure(cycle)
    title = figure.layout.annotations[4].text
    f0 = spectrum["base_frequency"]
    assert spectrum["dominant_frequency"] == f0 and not spectrum["broadband"]
    assert title == f"power spectrum of yt: dominant {f0:.3f} Hz, line spectrum, f0 = {f0:.3f} Hz"
    # The symmetric cycle's odd harmonics in the axis (6.4 Hz apart).
    labels = next(trace for trace in figure.data if trace.name == "harmonics")
    assert labels.text[:3] == ("f0", "3f0", "5f0") and len(labels.text) <= 6
    assert all(b - a >= 4.0 for a, b in itertools.pairwise(labels.x))
    # A document written before the dominant frequency was: its highest peak.
    older = {**spectrum, "dominant_frequency": None}
    highest = max(spectrum["peaks"], key=lambda p: p["power"])["frequency"]
    assert figure_style.dominant_frequency(older) == highest


@pytest.mark.slow
def test_the_overlay_puts_a_sweep_on_the_stable_branch_it_follows() -> None:
    """View 12 in Python: the reference bogie's sweep from 12 mm over 79.5-82.5 m/s, its
    stable symmetric hunting, lies on the continuation's stable first branch within 1 % in
    every measure (the same known answer as the page's overlay)."""
    from bogie.studies import registry
    from bogie.studies.figures import overlay_figure

    params = {"preset": "reference"}
    study = registry.get("continuation")
    options = study.options.model_validate(
        {"params": params, "v_min": 60.0, "v_max": 90.0, "max_points": 200, "switch": "none"}
    )
    document = study.document(options, list(study.records(options)))
    swept = SweepOptions(
        v_start=79.5,
        v_end=82.5,
        dv=1.0,
        transient=20.0,
        record=10.0,
        disturbance={"yw1": 0.012},
        keep=["yt", "yw1"],
    )
    result = SweepResult(REFERENCE, components=("yt", "yw1"))
    for record in sweep(REFERENCE, swept):
        result.add(record)
    for measure in figure_style.OVERLAY_MEASURES:
        figure = overlay_figure(result, document, measure)
        sweep_traces = [t for t in figure.data if t.name.startswith("sweep")]
        stable = [
            t for t in figure.data if t.name.startswith("branch 0") and t.line.dash == "solid"
        ]
        assert sweep_traces and stable, measure
        line = sorted(
            (x, y) for t in stable for x, y in zip(t.x, t.y, strict=True) if y is not None
        )
        xs, ys = [x for x, _ in line], [y for _, y in line]
        for x, y in zip(sweep_traces[0].x, sweep_traces[0].y, strict=True):
            on_branch = float(np.interp(x, xs, ys))
            assert y == pytest.approx(on_branch, rel=0.01), (measure, x)
    assert figure.layout.yaxis.title.text == figure_style.OVERLAY_MEASURES["period"]
