"""The figures' conventions (bogie.studies.figure_style): one number format on every axis, a
least span on the axes of section maps (a period-1 cycle's points coincide to 1e-9), and the
dashboard's copy of them current."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

import bogie
from bogie.studies import figure_style
from bogie.studies.analyze import analyze
from bogie.studies.figure_style import minimum_span, section_axis_range
from bogie.studies.figures import analysis_figure, resultant_diagram, sections_figure
from bogie.studies.sweep import SweepResult, sweep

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
    return analyze(REFERENCE, 95.0, transient=5.0, record=5.0, lyapunov=0).to_dict()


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
    for record in sweep(REFERENCE, 95.0, 95.5, 0.5, disturbance=bogie.state(yw1=0.012),
                        transient=5.0, record=3.0):  # fmt: skip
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
