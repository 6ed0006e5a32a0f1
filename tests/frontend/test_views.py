"""The dashboard's exports, links and comparisons in a real browser against a real server
(the fixtures of test_dashboard.py): every plot saves as a PNG and an SVG of the stated size,
a result downloads as the API serves it, a copied link reopens the same view, sweeps overlay
with a legend saying what differs, and the section maps keep a least span."""

from __future__ import annotations

import itertools
import json
import math
import re
import struct
import time
import xml.etree.ElementTree as ElementTree
from pathlib import Path
from typing import Any

import httpx2
import numpy as np
import pytest

from bogie.dynamics.classify import Classification, find_transitions
from bogie.dynamics.spectra import power_spectrum
from bogie.studies.figure_style import (
    EXPORT,
    dominant_frequency,
    minimum_span,
    section_axis_range,
    spectrum_labels,
)
from bogie.studies.figures import spectrum_title
from tests.app.live import LiveServer
from tests.frontend.test_dashboard import (
    RECORD_CSP_VIOLATIONS,
    browser,
    page,
    run_continuation,
    run_sweep,
    server,
    wait_status,
    webgl_pixels,
)

pytestmark = pytest.mark.slow
__all__ = ["browser", "page", "server"]  # the fixtures, shared with test_dashboard.py
SWEEP_PLOTS = ("resultant", "hysteresis", "sections")
ANALYSIS_PLOTS = ("phase", "poincare", "spectrum", "lyapunov", "series")


def download(page: Any, action: Any) -> bytes:
    with page.expect_download(timeout=60_000) as info:
        action()
    path = info.value.path()
    return Path(path).read_bytes()


def modebar_download(page: Any, plot: str, format: str) -> tuple[bytes, str]:
    page.hover(f"#{plot} .plot-container")
    button = f"#{plot} .modebar-btn[data-title^='Download {format.upper()}']"
    with page.expect_download(timeout=60_000) as info:
        page.click(button)
    return Path(info.value.path()).read_bytes(), info.value.suggested_filename


def png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n", data[:8]
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    width, height = struct.unpack(">II", data[16:24])
    return width, height


def svg_root(data: bytes) -> ElementTree.Element:
    root = ElementTree.fromstring(data)
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    return root


def svg_text(root: ElementTree.Element) -> str:
    return " ".join("".join(e.itertext()) for e in root.iter("{http://www.w3.org/2000/svg}text"))


def click_last_point(page: Any, plot: str = "resultant", trace: int = 1) -> dict[str, Any]:
    page.locator(f"#{plot}").scroll_into_view_if_needed()
    point: dict[str, Any] = page.evaluate(
        """([plot, k]) => {
        const gd = document.getElementById(plot), layout = gd._fullLayout;
        const trace = gd.data[k], i = trace.x.length - 1, box = gd.getBoundingClientRect();
        return {x: box.left + layout._size.l + layout.xaxis.d2p(trace.x[i]),
                y: box.top + layout._size.t + layout.yaxis.d2p(trace.y[i]),
                speed: trace.x[i], record: trace.customdata[i]};
    }""",
        [plot, trace],
    )
    page.mouse.move(point["x"], point["y"])
    page.mouse.click(point["x"], point["y"])
    return point


def wait_analysis(page: Any) -> None:
    page.wait_for_function(
        "window.bogieLab.analysis && document.getElementById('lyapunov').data !== undefined",
        timeout=180_000,
    )


def test_every_plot_saves_as_png_and_svg_at_publication_size(page: Any, tmp_path: Path) -> None:
    run_sweep(page)
    wait_status(page, "succeeded")
    job_id = page.evaluate("window.bogieLab.sweep.id")
    assert (EXPORT["width"], EXPORT["height"]) == (1600, 1000)
    for plot in SWEEP_PLOTS:
        data, name = modebar_download(page, plot, "png")
        assert png_size(data) == (1600, 1000), plot
        assert name == f"bogie-lab-{plot}-{job_id[:8]}.png"
        data, name = modebar_download(page, plot, "svg")
        root = svg_root(data)
        assert (root.get("width"), root.get("height")) == ("1600", "1000"), plot
        assert name == f"bogie-lab-{plot}-{job_id[:8]}.svg"
        text = svg_text(root)
        assert "speed V [m/s]" in text and "[mm]" in text, plot  # axis labels with units
        # Vector throughout: the WebGL points are drawn as SVG paths, no embedded picture.
        assert root.find(".//{http://www.w3.org/2000/svg}image") is None, plot
        assert len(root.findall(".//{http://www.w3.org/2000/svg}path")) > 22, plot
    click_last_point(page)
    wait_analysis(page)
    for plot in ANALYSIS_PLOTS:
        data, _ = modebar_download(page, plot, "png")
        assert png_size(data) == (1600, 1000), plot
        root = svg_root(modebar_download(page, plot, "svg")[0])
        assert (root.get("width"), root.get("height")) == ("1600", "1000"), plot
        assert re.search(r"\[(mm|s|Hz|1/s|mrad)\]", svg_text(root)), plot
    page.screenshot(path=str(tmp_path / "views-analysis.png"), full_page=True)


def test_a_result_downloads_as_the_api_serves_it(page: Any, server: LiveServer) -> None:
    run_sweep(page)
    wait_status(page, "succeeded")
    job_id = page.evaluate("window.bogieLab.sweep.id")
    base = f"{server.url}/api/v1/jobs/{job_id}/result"
    for format, query in (("json", {}), ("csv", {"format": "csv"})):
        data = download(page, lambda f=format: page.click(f"#sweep-view [data-result={f}]"))
        served = httpx2.get(base, params=query, timeout=30)
        assert data == served.content, format
    document = json.loads(download(page, lambda: page.click("#sweep-view [data-result=json]")))
    assert document["format"] == "bogie.sweep" and len(document["records"]) == 22
    csv_text = httpx2.get(base, params={"format": "csv"}, timeout=30).text
    assert csv_text.startswith("direction,speed,section,yt,yw1,classification,refined")
    # The analysis of a clicked point, too.
    click_last_point(page)
    wait_analysis(page)
    analysis = page.evaluate("window.bogieLab.analysisJob.id")
    data = download(page, lambda: page.click("#analysis-view [data-result=json]"))
    served = httpx2.get(f"{server.url}/api/v1/jobs/{analysis}/result", timeout=30)
    assert data == served.content and json.loads(data)["format"] == "bogie.analysis"
    data = download(page, lambda: page.click("#analysis-view [data-result=csv]"))
    assert (
        data
        == httpx2.get(
            f"{server.url}/api/v1/jobs/{analysis}/result", params={"format": "csv"}, timeout=30
        ).content
    )


def test_a_copied_link_reopens_the_same_view(page: Any, browser: Any, server: LiveServer) -> None:
    run_sweep(page)
    wait_status(page, "succeeded")
    job_id = page.evaluate("window.bogieLab.sweep.id")
    point = click_last_point(page)
    wait_analysis(page)
    page.select_option("#series-component", "dpst")
    page.check("input[name=shown-direction][value=down]")
    link = page.url
    assert f"sweep={job_id}" in link and f"point=up:{point['speed']}" in link
    assert "component=dpst" in link and "shown=down" in link
    first = page.evaluate("window.bogieLab.analysis")
    again = browser.new_page(viewport={"width": 1400, "height": 1000}, bypass_csp=True)
    errors: list[str] = []
    again.on("pageerror", lambda error: errors.append(str(error)))
    try:
        again.goto(link)
        again.wait_for_function("document.body.dataset.ready === 'true'", timeout=30_000)
        wait_analysis(again)
        assert again.evaluate("window.bogieLab.sweep.id") == job_id
        assert again.evaluate("window.bogieLab.point") == {
            "direction": "up",
            "speed": point["speed"],
        }
        assert again.eval_on_selector("#series-component", "s => s.value") == "dpst"
        assert (
            again.evaluate("document.querySelector('input[name=shown-direction]:checked').value")
            == "down"
        )
        assert again.evaluate("document.getElementById('series').data[0].name") == "dpst"
        title = again.evaluate("document.getElementById('resultant').layout.title.text")
        assert title == "Resultant bifurcation diagram, down sweep"
        analysis = again.evaluate("window.bogieLab.analysis")
        assert analysis["speed"] == first["speed"] == point["speed"]
        assert analysis["settings"]["initial_state"] == first["settings"]["initial_state"]
        assert analysis["classification"] == first["classification"]
        assert again.inner_text("#analysis-title") == (
            f"Analysis at V = {point['speed']:g} m/s (up sweep)"
        )
        assert again.url == link  # the reopened view writes the same address
        # A link to another point of the same sweep, followed in the same page.
        speeds = again.evaluate(
            "window.bogieLab.records.filter(r => r.direction === 'down').map(r => r.speed)"
        )
        other = link.replace(f"point=up:{point['speed']}", f"point=down:{speeds[3]}")
        again.evaluate(f"window.location.hash = {json.dumps(other.split('#', 1)[1])}")
        again.wait_for_function(
            f"window.bogieLab.analysis && window.bogieLab.analysis.speed === {speeds[3]}",
            timeout=120_000,
        )
        assert again.inner_text("#analysis-title") == (
            f"Analysis at V = {speeds[3]:g} m/s (down sweep)"
        )
        assert again.url == other
        assert errors == []
    finally:
        again.close()


def test_sweeps_overlay_with_a_legend_of_what_differs(
    page: Any, server: LiveServer, tmp_path: Path
) -> None:
    run_sweep(page)
    wait_status(page, "succeeded")
    first = page.evaluate("window.bogieLab.sweep.id")
    page.fill("textarea[name=overrides]", "mu=0.3")
    run_sweep(page)
    page.wait_for_function(f"window.bogieLab.sweep.id !== {first!r}")
    wait_status(page, "succeeded")
    second = page.evaluate("window.bogieLab.sweep.id")
    page.wait_for_selector(f"#jobs li.current[data-id='{second}']:has-text('succeeded')")
    page.check(f"#jobs li[data-id='{first}'] input.compare")
    page.wait_for_function("document.getElementById('resultant').data.length === 4", timeout=30_000)
    preset = page.eval_on_selector("#preset", "s => s.value")
    mu = httpx2.get(f"{server.url}/api/v1/presets/{preset}", timeout=10).json()["values"]["mu"]
    resultant = page.evaluate(
        "document.getElementById('resultant').data.map(t => [t.name, t.x, t.y])"
    )
    names = [name for name, _, _ in resultant]
    assert names == ["mu=0.3: up Σ1", "mu=0.3: up R(Σ2)", f"mu={mu}: up Σ1", f"mu={mu}: up R(Σ2)"]
    legend = page.evaluate("document.getElementById('resultant').layout.legend.title.text")
    assert legend == "what differs: mu"
    # The points are each sweep's own, as the API gives them.
    for (_, x, y), job in ((resultant[0], second), (resultant[2], first)):
        document = httpx2.get(f"{server.url}/api/v1/jobs/{job}/result", timeout=30).json()
        up = sorted(
            (r for r in document["records"] if r["direction"] == "up"), key=lambda r: r["index"]
        )
        assert x == [r["speed"] for r in up for _ in r["sigma1"]["yt"]]
        assert y == pytest.approx([1e3 * v for r in up for v in r["sigma1"]["yt"]], rel=1e-12)
    hysteresis = page.evaluate("document.getElementById('hysteresis').data.map(t => t.name)")
    assert len(hysteresis) == 8 and hysteresis[2] == "mu=0.3: down Σ1"
    assert "what differs: mu" in page.inner_text("#compare-status")
    assert f"compare={first}" in page.url
    # What differs, computed from the requests: the preset's value where one has no override.
    specs = [
        httpx2.get(f"{server.url}/api/v1/jobs/{j}", timeout=10).json()["spec"]
        for j in (first, second)
    ]
    specs[1]["dv"] = 0.25
    diff = page.evaluate(
        """async ([specs, presets]) => (await import('/ui/compare.js'))
            .specDifferences(specs, new Map(Object.entries(presets)))""",
        [specs, {preset: {"mu": mu}}],
    )
    assert diff == {"keys": ["mu", "dv"], "labels": [f"mu={mu}, dv=0.5", "mu=0.3, dv=0.25"]}
    # A user preset saved from another with one value changed: that value is named, beside
    # the presets' names; presets that differ in many values are named by their names only.
    mine = {**specs[0], "params": {"preset": "mine", "overrides": {}}}
    many = {**specs[0], "params": {"preset": "other", "overrides": {}}}
    base = {"mu": mu, "W": 1.0, "a0": 0.75, "r0": 0.45, "mw": 1500.0}
    values = {
        preset: base,
        "mine": {**base, "mu": 0.3},
        "other": {k: 2 * v for k, v in base.items()},
    }
    for pair, expected in (
        (
            [specs[0], mine],
            {
                "keys": ["preset", "mu"],
                "labels": [f"preset={preset}, mu={mu}", "preset=mine, mu=0.3"],
            },
        ),
        ([specs[0], many], {"keys": ["preset"], "labels": [f"preset={preset}", "preset=other"]}),
    ):
        diff = page.evaluate(
            """async ([specs, presets]) => (await import('/ui/compare.js'))
                .specDifferences(specs, new Map(Object.entries(presets)))""",
            [pair, values],
        )
        assert diff == expected
    page.screenshot(path=str(tmp_path / "views-compare.png"), full_page=True)
    # A click on the shown sweep's points still analyses that speed.
    page.uncheck(f"#jobs li[data-id='{first}'] input.compare")
    page.wait_for_function("document.getElementById('resultant').data.length === 3")


def test_the_section_maps_of_a_period_1_cycle_keep_a_least_span(
    page: Any, server: LiveServer
) -> None:
    spec = {
        "kind": "analysis",
        "params": {"preset": "reference"},
        "speed": 95.0,
        "disturbance": {"yw1": 0.012},
        "transient": 5.0,
        "record": 5.0,
        "sample_rate": 200.0,
    }
    job = httpx2.post(f"{server.url}/api/v1/jobs", json=spec, timeout=30).json()
    deadline = time.monotonic() + 120
    while httpx2.get(f"{server.url}/api/v1/jobs/{job['id']}", timeout=10).json()["status"] != (
        "succeeded"
    ):
        assert time.monotonic() < deadline
        time.sleep(0.5)
    analysis = httpx2.get(f"{server.url}/api/v1/jobs/{job['id']}/result", timeout=30).json()
    assert analysis["classification"]["label"] == "periodic 1/1, symmetric"
    shown = page.evaluate(
        """async (analysis) => {
            const views = await import('/ui/views.js');
            const figure = views.analysisFigures(analysis).poincare;
            const gd = document.getElementById('poincare');
            await Plotly.newPlot(gd, figure.data, figure.layout);
            const ticks = (axis) => [...gd.querySelectorAll(`.${axis}tick text`)]
                .map((t) => t.textContent);
            return {layout: figure.layout, xticks: ticks('x'), yticks: ticks('y'),
                    x2ticks: ticks('x2'), y2ticks: ticks('y2'),
                    full: ['xaxis', 'yaxis', 'xaxis2', 'yaxis2'].map(
                        (a) => gd._fullLayout[a].exponentformat)};
        }""",
        analysis,
    )
    for section, suffix in ((1, ""), (2, "2")):
        for letter, name in (("x", "yt"), ("y", "yw1")):
            values = [1e3 * v for v in analysis[f"sigma{section}"][name]]
            assert max(values) - min(values) < 1e-5  # the points coincide
            low, high = shown["layout"][f"{letter}axis{suffix}"]["range"]
            assert high - low >= 0.1 * 1e3 * analysis["amplitude"][name] * (1 - 1e-12)
            assert low < min(values) and max(values) < high
            expected = section_axis_range(values, 1e3 * analysis["amplitude"][name])
            assert [low, high] == pytest.approx(expected, rel=1e-12)  # the core's rule
            ticks = shown[f"{letter}{suffix}ticks"]
            assert len(ticks) >= 3 and len(set(ticks)) == len(ticks), ticks  # distinct ticks
    assert shown["full"] == ["power"] * 4  # the template reaches every axis


# Amplitudes [mm]: unknown (None, NaN, infinite), zero and signed zero, below, at and above
# the floor's amplitude (MIN_SPAN_FLOOR / MIN_SPAN_FRACTION = 0.01), ordinary, extreme.
AMPLITUDES = [
    None,
    math.nan,
    math.inf,
    -math.inf,
    0.0,
    -0.0,
    5e-324,
    1e-9,
    0.0099999999,
    0.01,
    0.0100000001,
    8.4,
    -8.4,
    8.5,
    -5.0,
    1e300,
    1.7976931348623157e308,
]
# Section points [mm]: none, none finite, one, coinciding to 1e-9, spread less, as much as and
# more than the floor, symmetric about 0, huge.
POINTS = [
    [],
    [math.nan, math.inf],
    [2.0],
    [8.44, 8.44 + 1e-9, 8.44 - 1e-9],
    [1.0, 1.2],
    [1.0, 3.0],
    [0.0, 1e-3],
    [0.0, 9.99e-4],
    [math.nan, 2.0, -math.inf],
    [0.0, -0.0],
    [-5.0, -4.99],
    [1e308, -1e308],
]


def test_the_page_draws_the_least_span_by_the_core_s_rule_exactly(page: Any) -> None:
    """The page's minimumSpan and sectionAxisRange (views.js) are the core's minimum_span and
    section_axis_range (figure_style.py), evaluated in the browser on a table of inputs: the
    same numbers to the last bit (the constants come from the generated figure_style.js)."""
    cases = [(points, amplitude) for points in POINTS for amplitude in AMPLITUDES]
    spans, ranges, unset = page.evaluate(
        """async ([amplitudes, cases]) => { const views = await import('/ui/views.js');
            return [amplitudes.map((a) => views.minimumSpan(a)),
                    cases.map(([v, a]) => views.sectionAxisRange(v, a)),
                    [views.minimumSpan(undefined), views.sectionAxisRange([2.0], undefined)]];
        }""",
        [AMPLITUDES, cases],
    )
    assert spans == [minimum_span(a) for a in AMPLITUDES]
    assert ranges == [section_axis_range(v, a) for v, a in cases]
    assert unset == [minimum_span(None), section_axis_range([2.0], None)]  # JS's undefined
    assert ranges.count(None) not in (0, len(cases))  # both outcomes are compared


def test_the_spectrum_writes_powers_of_ten_not_si_prefixes(page: Any) -> None:
    run_sweep(page)
    wait_status(page, "succeeded")
    click_last_point(page)
    wait_analysis(page)

    def ticks() -> list[str]:
        texts = page.evaluate(
            "[...document.querySelectorAll('#spectrum .ytick text')].map(t => t.textContent)"
        )
        return [t.replace("\u200b", "") for t in texts]

    shown = ticks()
    assert shown, "no tick labels"
    for tick in shown:
        assert re.fullmatch(r"10[−-]?\d+|\d+(\.\d+)?", tick), shown  # 10⁻⁵, never 100µ or 1p
    # Plotly's own default on the same axis writes SI prefixes: what the check would catch.
    page.evaluate("Plotly.relayout('spectrum', {'yaxis.exponentformat': 'B'})")
    assert any(re.search(r"[µnpfa]$", tick) for tick in ticks()), ticks()


def spectrum_of(f0: float, orders: range, decay: float, seconds: float = 40.0) -> dict[str, Any]:
    """The core's spectrum (``Spectrum.as_dict``, as in a bogie.analysis document) of a
    periodic signal with the harmonics ``orders`` of ``f0``, amplitude ``decay**n``."""
    t = np.arange(0.0, seconds, 1 / 200)
    x = sum(decay**n * np.sin(2 * np.pi * n * f0 * t + n) for n in orders)
    return {"component": "yt", **power_spectrum(x, 200.0).as_dict(with_arrays=False)}


def made_up(f0: float, orders: range, broadband: bool) -> dict[str, Any]:
    """A spectrum entry with a line at each order of ``f0``, named by its order."""
    peaks = [{"frequency": n * f0, "power": 1.0 / n**2, "harmonic": n} for n in orders]
    entry = {"component": "yt", "peaks": peaks, "broadband": broadband, "base_frequency": f0}
    return {**entry, "dominant_frequency": None}


SPECTRA = [
    spectrum_of(3.896, range(1, 12, 2), 0.5),  # a symmetric cycle's odd harmonics
    spectrum_of(0.772, range(1, 26), 0.6),  # harmonics closer than a label's width
    {**spectrum_of(0.772, range(1, 26), 0.6), "broadband": True},
    made_up(0.772, range(1, 26), False),  # 25 named lines (no dominant entry: the highest)
    made_up(0.772, range(1, 26), True),
    made_up(7.5, range(1, 8), False),  # beyond the axis
    made_up(3.0, range(1, 14), False),  # six labels, every other harmonic
    {"component": "dpst", "peaks": [], "broadband": False, "base_frequency": None},
]


def test_the_page_labels_a_spectrum_by_the_core_s_rule(page: Any) -> None:
    """The page's spectrumLabels, dominantFrequency and spectrumTitle (views.js) are the core's
    spectrum_labels, dominant_frequency and spectrum_title (figure_style.py, figures.py) on a
    table of spectra: the same labels, frequencies and titles."""
    labels, dominants, titles = page.evaluate(
        """async (spectra) => { const views = await import('/ui/views.js');
            return [spectra.map((s) => views.spectrumLabels(s)),
                    spectra.map((s) => views.dominantFrequency(s)),
                    spectra.map((s) => views.spectrumTitle(s))];
        }""",
        SPECTRA,
    )
    assert labels == [spectrum_labels(s) for s in SPECTRA]
    assert dominants == [dominant_frequency(s) for s in SPECTRA]
    assert titles == [(t := spectrum_title(s))[0].upper() + t[1:] for s in SPECTRA]
    assert [len(shown) for shown in labels] == [5, 1, 0, 5, 0, 5, 6, 0]


def _motion(kind: str, points: tuple[int, int] | None, symmetric: bool | None, size: float) -> Any:
    return Classification(kind, points, symmetric, 0.0, size)


# Motion along a made-up sweep: every kind of change the classifier names, an amplitude jump
# (a fold) among them, and a jump too small to name.
CHANGES_ALONG = [
    _motion("stationary", None, None, 0.0),
    _motion("periodic", (1, 1), True, 5.0),
    _motion("periodic", (1, 1), True, 5.5),
    _motion("periodic", (1, 1), True, 9.0),
    _motion("periodic", (2, 2), True, 9.0),
    _motion("periodic", (1, 1), True, 9.0),
    _motion("periodic", (1, 1), False, 9.0),
    _motion("periodic", (3, 2), False, 9.0),
    _motion("irregular", None, False, 9.0),
    _motion("irregular", None, True, 9.0),
    _motion("transient", None, None, 9.0),
    _motion("periodic", (1, 1), True, 9.0),
    _motion("stationary", None, None, 0.0),
]


def test_the_page_marks_the_changes_of_a_sweep_as_the_core_names_them(page: Any) -> None:
    """views.transitions of streamed records: the core's find_transitions, speed and words."""
    speeds = [80.0 + k for k in range(len(CHANGES_ALONG))]
    records = [
        {"speed": v, "classification": c.as_dict()}
        for v, c in zip(speeds, CHANGES_ALONG, strict=True)
    ]
    marked = page.evaluate(
        "async (records) => (await import('/ui/views.js')).transitions(records)", records
    )
    core = find_transitions(speeds, CHANGES_ALONG)
    assert [(m["speed"], m["label"]) for m in marked] == [
        (0.5 * (t.before + t.after), t.label) for t in core
    ]
    assert len(core) == len(CHANGES_ALONG) - 2  # (all but the small jump at 82 m/s)
    assert "amplitude jump" in core[1].label and "period doubling 1 -> 2" in core[2].label


def drawn_labels(page: Any) -> list[dict[str, Any]]:
    """The harmonic labels the spectrum plot shows: text and box on the page [px]."""
    shown: list[dict[str, Any]] = page.evaluate("""() =>
        [...document.querySelectorAll('#spectrum .scatterlayer .textpoint text')]
            .filter((t) => t.textContent !== '').map((t) => {
                const box = t.getBoundingClientRect();
                return {text: t.textContent, left: box.left, right: box.right, top: box.top,
                        bottom: box.bottom};
            })""")
    return shown


def apart(labels: list[dict[str, Any]]) -> bool:
    """No two labels' boxes overlap."""
    pairs = itertools.combinations(labels, 2)
    return all(
        a["right"] <= b["left"]
        or b["right"] <= a["left"]
        or a["bottom"] <= b["top"]
        or b["bottom"] <= a["top"]
        for a, b in pairs
    )


def inside(page: Any, selector: str, container: str) -> bool:
    """Whether the drawn box of ``selector`` lies within that of ``container`` (to a pixel)."""
    return page.evaluate(
        """([inner, outer]) => {
            const a = document.querySelector(inner).getBoundingClientRect();
            const b = document.querySelector(outer).getBoundingClientRect();
            return a.left >= b.left - 1 && a.right <= b.right + 1 && a.top >= b.top - 1
                && a.bottom <= b.bottom + 1 && a.width > 0;
        }""",
        [selector, container],
    )


def test_the_spectrum_names_its_dominant_frequency_and_at_most_six_harmonics_apart(
    page: Any, tmp_path: Path
) -> None:
    """The analysis of a point of a sweep of the default bogie (gao2012) at 135.5 m/s, as a
    user sees it: the title names the highest peak; a broadband spectrum labels none of its
    peaks, a line spectrum at most six of its harmonics, their boxes apart on the page."""
    run_sweep(page, v_start="134", v_end="135.5", dv="0.5")
    wait_status(page, "succeeded")
    point = click_last_point(page)  # the up sweep's last point
    wait_analysis(page)
    analysis = page.evaluate("window.bogieLab.analysis")
    assert point["speed"] == analysis["speed"] == 135.5
    spectrum = analysis["spectrum"]
    highest = max(spectrum["peaks"], key=lambda p: p["power"])
    assert spectrum["dominant_frequency"] == highest["frequency"]
    title = page.evaluate("document.getElementById('spectrum').layout.title.text")
    assert "<br>" in title  # (on two lines: the whole of it inside the plot)
    title = title.replace("<br>", " ")
    assert inside(page, "#spectrum .gtitle", "#spectrum")
    assert title.startswith(f"Power spectrum of yt: dominant {highest['frequency']:.3f} Hz")
    labels = drawn_labels(page)
    assert [label["text"] for label in labels] == [p["text"] for p in spectrum_labels(spectrum)]
    assert len(labels) <= 6 and apart(labels)
    if spectrum["broadband"]:  # (the irregular motion the sweep reaches there)
        assert labels == [] and title.endswith(", broadband")
        assert spectrum["base_frequency"] is None and spectrum["harmonics"] == []
    page.locator("#analysis-view").screenshot(path=str(tmp_path / "spectrum-135.5.png"))
    # Line spectra drawn in the same plot: labels, at most six, apart on the page.
    for case, expected in ((SPECTRA[0], 5), (SPECTRA[1], 1), (SPECTRA[3], 5), (SPECTRA[6], 6)):
        page.evaluate(
            """async ([analysis, spectrum]) => {
                const views = await import('/ui/views.js');
                const frequency = spectrum.peaks.map((p) => p.frequency);
                const figure = views.analysisFigures({...analysis, spectrum: {...spectrum,
                    frequency, power: spectrum.peaks.map((p) => p.power)}}).spectrum;
                await Plotly.react('spectrum', figure.data, figure.layout);
            }""",
            [analysis, case],
        )
        labels = drawn_labels(page)
        assert [label["text"] for label in labels] == [p["text"] for p in spectrum_labels(case)]
        assert len(labels) == expected and apart(labels), labels
    page.locator("#spectrum").screenshot(path=str(tmp_path / "spectrum-six-labels.png"))


def run_study(page: Any, name: str, **options: str) -> str:
    page.select_option("#study-name", name)
    for option, value in options.items():
        selector = f"#study-options [data-option={option}]"
        if value in ("true", "false"):
            page.set_checked(selector, value == "true")
        else:
            page.fill(selector, value)
    before = page.evaluate("window.bogieLab.study && window.bogieLab.study.job.id")
    page.click("#run-study")
    page.wait_for_function(
        f"window.bogieLab.study && window.bogieLab.study.job.id !== {json.dumps(before)} "
        "&& window.bogieLab.study.end",
        timeout=180_000,
    )
    return str(page.evaluate("window.bogieLab.study.job.id"))


def test_a_lyapunov_job_shows_the_convergence_of_its_exponents(
    page: Any, server: LiveServer
) -> None:
    job = run_study(
        page, "lyapunov", speed="95", count="2", transient="2", duration="10", check="true"
    )
    document = httpx2.get(f"{server.url}/api/v1/jobs/{job}/result", timeout=30).json()
    result, check = document["lyapunov"], document["lyapunov_check"]
    traces = page.evaluate("document.getElementById('study-plot').data")
    assert [t["name"] for t in traces] == [
        f"λ1 = {result['exponents'][0]:+.4f} ± {result['error'][0]:.4f}",
        f"λ2 = {result['exponents'][1]:+.4f} ± {result['error'][1]:.4f}",
        f"λ1 (two trajectories) = {check['exponents'][0]:+.4f}",
    ]
    assert traces[0]["x"] == result["times"] and len(result["times"]) == 20
    assert traces[1]["y"] == [row[1] for row in result["running"]]
    title = page.evaluate("document.getElementById('study-plot').layout.title.text")
    assert title.endswith(f"({document['classification']['label']})")
    assert page.is_visible("#study-plot")
    data = download(page, lambda: page.click("#study-view [data-result=csv]"))
    served = httpx2.get(
        f"{server.url}/api/v1/jobs/{job}/result", params={"format": "csv"}, timeout=30
    )
    assert data == served.content and data.startswith(b"time,lambda1,lambda2")


def test_a_calibration_draws_its_evaluations_as_they_come(
    page: Any, server: LiveServer, tmp_path: Path
) -> None:
    page.select_option("#preset", "reference")
    # The command line's syntax typed into the JSON field: refused naming it, nothing runs.
    jobs = httpx2.get(f"{server.url}/api/v1/jobs", params={"limit": 500}, timeout=10).json()
    page.select_option("#study-name", "calibration")
    example = page.input_value("#study-options [data-option=unknowns]")
    page.fill("#study-options [data-option=unknowns]", "kpy=1e6:1e7")
    page.click("#run-study")
    page.wait_for_function("document.querySelector('#study-errors').textContent !== ''")
    assert page.inner_text("#study-errors") == (f"unknowns: not valid JSON; for example {example}")
    again = httpx2.get(f"{server.url}/api/v1/jobs", params={"limit": 500}, timeout=10).json()
    assert len(again["jobs"]) == len(jobs["jobs"])
    page.fill("#study-options [data-option=unknowns]", example)
    job = run_study(page, "calibration", max_evaluations="6")
    document = httpx2.get(f"{server.url}/api/v1/jobs/{job}/result", timeout=30).json()
    evaluations = document["evaluations"]
    assert len(evaluations) >= 3
    figure = page.evaluate("document.getElementById('study-plot').data")
    cost = next(t for t in figure if t["name"] == "cost")
    fine = [e for e in evaluations if not e["failure"]]
    assert cost["x"] == [e["index"] for e in fine]
    assert cost["y"] == pytest.approx([e["cost"] for e in fine], rel=1e-12)
    residual = next(t for t in figure if t["name"] == "hopf_speed")
    assert residual["y"] == pytest.approx([e["residuals"]["hopf_speed"] for e in fine])
    layout = page.evaluate("document.getElementById('study-plot').layout")
    assert layout["yaxis"]["type"] == "log"
    assert layout["title"]["text"] == f"Calibration: {len(evaluations)} evaluations"
    # The fit shown as the document has it: its values, its targets, its sensitivities; the
    # result's text with the evaluations counted (the fitted values are not cut off).
    rows = page.eval_on_selector_all(
        "#calibration-unknowns tbody tr",
        "rows => rows.map(r => [...r.cells].map(c => c.textContent))",
    )
    assert [(r[0], float(r[2])) for r in rows] == [
        (u["name"], pytest.approx(u["fitted"], rel=1e-5)) for u in document["unknowns"]
    ]
    targets = page.eval_on_selector_all(
        "#calibration-targets tbody tr", "rows => rows.map(r => r.cells[0].textContent)"
    )
    assert targets == [t["key"] for t in document["targets"]]
    heatmap = page.evaluate("document.getElementById('calibration-sensitivity').data[0]")
    assert heatmap["z"] == document["sensitivity"]["matrix"]
    shown = json.loads(page.inner_text("#study-result"))
    assert shown["evaluations"] == f"{len(evaluations)} evaluations"
    assert shown["unknowns"] == document["unknowns"]
    # Applied to the editor: the fitted values are the form's overrides of its preset.
    page.click("#apply-fit")
    fitted = {u["name"]: u["fitted"] for u in document["unknowns"]}
    lines = [line.split("=") for line in page.input_value("textarea[name=overrides]").splitlines()]
    assert [(k, float(v)) for k, v in lines] == list(fitted.items())
    name = next(iter(fitted))
    page.wait_for_function(
        f"document.querySelector('#editor-table tr[data-name={name}]').classList.contains('edited')"
    )
    page.locator("#study-view").screenshot(path=str(tmp_path / "calibration.png"))


def test_continuations_overlay_and_reopen_from_a_link(
    page: Any, browser: Any, server: LiveServer, tmp_path: Path
) -> None:
    page.select_option("#preset", "reference")
    first = run_continuation(page, 40)
    second = run_continuation(page, 25)
    # (The list is drawn again when a continuation ends: check a box of the last one.)
    page.wait_for_selector(
        f"#continuation-jobs li.current[data-id='{second}']:has-text('succeeded')"
    )
    page.check(f"#continuation-jobs li[data-id='{first}'] input.compare")
    page.wait_for_function(
        "document.getElementById('branch').data.some(t => t.name === 'max_points=40')",
        timeout=30_000,
    )

    def drawn(view: Any) -> tuple[str, dict[str, list[float]]]:
        figure = view.evaluate(
            "(() => { const gd = document.getElementById('branch');"
            " return {title: gd.layout.legend.title.text, data: gd.data}; })()"
        )
        speeds: dict[str, list[float]] = {}
        for trace in figure["data"]:
            if not trace["name"].endswith("special points"):
                speeds.setdefault(trace["name"], []).extend(trace["x"])
        return figure["title"], speeds

    title, speeds = drawn(page)
    assert title == "what differs: max_points"
    assert set(speeds) == {"max_points=25", "max_points=40"}
    for job, label in ((first, "max_points=40"), (second, "max_points=25")):
        document = httpx2.get(f"{server.url}/api/v1/jobs/{job}/result", timeout=30).json()
        assert set(speeds[label]) == {p["value"] for p in document["branch_periodic"]}
    marks = page.evaluate(
        "document.getElementById('branch').data.filter(t => t.name.endsWith('special points'))"
        ".map(t => t.text[0])"
    )
    assert marks == ["A", "A"]  # each tree's Hopf point
    link = page.url
    assert f"continuation={second}" in link and f"compare_continuations={first}" in link
    page.locator("#continuation-view").screenshot(path=str(tmp_path / "continuations.png"))
    again = browser.new_page(viewport={"width": 1400, "height": 1000}, bypass_csp=True)
    try:
        again.goto(link)
        again.wait_for_function("document.body.dataset.ready === 'true'", timeout=30_000)
        # (A finished job's status is shown at once, its records come after: wait for them.)
        count = httpx2.get(f"{server.url}/api/v1/jobs/{second}", timeout=10).json()["records"]
        again.wait_for_function(
            "window.bogieLab.continuation && window.bogieLab.continuation.records.length === "
            f"{count} && (document.getElementById('branch').data || [])"
            ".some((t) => t.name === 'max_points=40')",
            timeout=60_000,
        )
        assert drawn(again) == (title, speeds)
        assert again.evaluate("window.bogieLab.continuation.job.id") == second
    finally:
        again.close()


def test_downloads_carry_the_token_of_a_closed_service(
    browser: Any, tmp_path_factory: pytest.TempPathFactory
) -> None:
    token = "s3cret-s3cret-s3cret"
    closed = LiveServer(
        tmp_path_factory.mktemp("closed") / "jobs.sqlite", workers=1, BOGIE_TOKEN=token
    ).start()
    view = browser.new_page(bypass_csp=True)
    try:
        view.goto(closed.url)
        view.wait_for_function("document.body.dataset.ready === 'true'", timeout=30_000)
        view.fill("#token", token)
        view.dispatch_event("#token", "change")
        run_sweep(view)
        wait_status(view, "succeeded")
        job_id = view.evaluate("window.bogieLab.sweep.id")
        base = f"{closed.url}/api/v1/jobs/{job_id}/result"
        assert httpx2.get(base, timeout=10).status_code == 401  # reads need the token
        headers = {"authorization": f"Bearer {token}"}
        for format, query in (("json", {}), ("csv", {"format": "csv"})):
            data = download(view, lambda f=format: view.click(f"#sweep-view [data-result={f}]"))
            assert data == httpx2.get(base, params=query, headers=headers, timeout=30).content
    finally:
        view.close()
        closed.stop()


def test_the_downloads_work_under_the_pages_csp(browser: Any, server: LiveServer) -> None:
    """Pictures are drawn through data: and blob: images and saved through blob: links: with
    the Content-Security-Policy enforced (none of it refused) they still come, an SVG vector
    throughout though the page draws the points with WebGL."""
    view = browser.new_page(viewport={"width": 1400, "height": 1000})
    view.add_init_script(RECORD_CSP_VIOLATIONS)
    errors: list[str] = []
    view.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    view.on("pageerror", lambda error: errors.append(str(error)))

    def until(expression: str, timeout: float = 120.0) -> None:
        deadline = time.monotonic() + timeout
        while not view.evaluate(expression):  # (CDP evaluation: not subject to the CSP)
            assert time.monotonic() < deadline, expression
            time.sleep(0.1)

    try:
        view.goto(server.url)
        until("document.body.dataset.ready === 'true'")
        run_sweep(view)
        until("document.querySelector('#sweep-status').textContent.includes('succeeded')")
        assert view.evaluate("window.bogieLab.records.length") == 22
        assert view.evaluate("document.querySelectorAll('.no-webgl').length") == 0
        until("document.querySelectorAll('#resultant canvas.gl-canvas-context').length === 1")
        assert webgl_pixels(view, "resultant") > 100  # the points, drawn with WebGL
        drawn = view.evaluate(
            "document.getElementById('resultant').data.slice(0, 2)"
            ".reduce((n, t) => n + t.x.length, 0)"
        )
        assert png_size(modebar_download(view, "resultant", "png")[0]) == (1600, 1000)
        # The SVG has them as SVG paths, one a point, no picture of the WebGL canvas.
        root = svg_root(modebar_download(view, "resultant", "svg")[0])
        assert root.find(".//{http://www.w3.org/2000/svg}image") is None
        paths = root.iter("{http://www.w3.org/2000/svg}path")
        points = [p for p in paths if "point" in p.get("class", "").split()]
        assert len(points) >= drawn > 20
        root = svg_root(modebar_download(view, "hysteresis", "svg")[0])
        assert (root.get("width"), root.get("height")) == ("1600", "1000")
        job_id = view.evaluate("window.bogieLab.sweep.id")
        data = download(view, lambda: view.click("#sweep-view [data-result=json]"))
        assert json.loads(data)["job"]["id"] == job_id
        assert view.evaluate("window.cspViolations") == [] and errors == []
    finally:
        view.close()


# One record of each codimension-2 point a map marks (of several kinds where it has them).
MAP_POINTS = [
    {"type": "generalised_hopf", "value": 1.0, "hopf_speed": 90.0},
    {"type": "double_hopf", "kind": "double_hopf", "value": 2.0, "hopf_speed": 91.0},
    {"type": "double_hopf", "kind": "zero_hopf", "value": 2.5, "hopf_speed": 91.5},
    {"type": "curve_grazing", "kind": "grazing_fold", "value": 3.0, "speed": 75.0},
    {"type": "cusp", "value": 4.0, "speed": 76.0},
    {"type": "curve_turn", "value": 5.0, "speed": 85.0},
    {"type": "curve_crossing", "kind": "fold_period_doubling", "value": 6.0, "speed": 77.0},
    {"type": "curve_crossing", "kind": "fold_fold_fold", "value": 6.5, "speed": 77.5},
]


def test_the_page_marks_a_maps_codimension_2_points_as_the_core_s_figure_does(page: Any) -> None:
    """views.mapFigure and the map study's figure (both from figure_style.MAP_MARKERS) draw
    the same markers: one trace per kind of point, of the same name, symbol, places and
    labels (a kind's name in the field, else its kind with hyphens)."""
    from bogie.studies import registry
    from bogie.studies.map import MapOptions

    study = registry.get("map")
    found = MapOptions(parameter="k0", start=1e7, stop=2e7)
    assert study.figure is not None
    core = study.figure(study.document(found, MAP_POINTS))
    drawn = page.evaluate(
        "async (records) => (await import('/ui/views.js')).mapFigure(records).data", MAP_POINTS
    )
    page_markers = [t for t in drawn if t["mode"] == "markers+text"]
    core_markers = [t for t in core.data if t.mode == "markers+text"]
    assert len(page_markers) == len(core_markers) == 6
    for shown, made in zip(page_markers, core_markers, strict=True):
        assert shown["name"] == made.name
        assert shown["marker"]["symbol"] == made.marker.symbol
        assert shown["x"] == list(made.x) and shown["y"] == list(made.y)
        assert shown["text"] == list(made.text)
        assert shown["textposition"] == made.textposition
    labels = [text for t in page_markers for text in t["text"]]
    assert labels == [
        "GH",
        "HH",
        "ZH",
        "grazing-fold",
        "cusp",
        "turn",
        "fold-flip",
        "fold-fold-fold",
    ]


def test_a_critical_speed_map_is_drawn_and_a_click_continues_at_its_value(
    page: Any, server: LiveServer, tmp_path: Path
) -> None:
    """View 13: a map of gao2012's Hopf point against the flange stiffness (which it does not
    depend on), the page's curves the document's (the continued one and the grid's); a click
    on its last point starts the
    continuation of that bogie, the parameter at the point's value among its overrides."""
    page.select_option("#study-name", "map")
    page.select_option("#study-options [data-option=parameter]", "k0")
    job = run_study(page, "map", start="1e7", stop="2e7", count="3", curves="hopf")
    document = httpx2.get(f"{server.url}/api/v1/jobs/{job}/result", timeout=30).json()
    figure = page.evaluate("document.getElementById('study-plot').data")
    assert [t["name"] for t in figure] == ["V_A (continued)", "V_A"]  # (no GH: one type)
    continued, grid = figure
    assert continued["x"] == [p["value"] for p in document["hopf_curve"]]
    assert continued["y"] == [p["hopf_speed"] for p in document["hopf_curve"]]
    assert grid["x"] == [p["value"] for p in document["points"]] == [1e7, 1.5e7, 2e7]
    assert grid["y"] == [p["hopf_speed"] for p in document["points"]]
    title = page.evaluate("document.getElementById('study-plot').layout.title.text")
    assert title == "Critical speeds against k0"
    page.locator("#study-view").screenshot(path=str(tmp_path / "map.png"))
    before = page.evaluate("window.bogieLab.continuation && window.bogieLab.continuation.job.id")
    page.evaluate(
        "document.getElementById('study-plot').emit('plotly_click', {points: [{x: 2e7}]})"
    )
    page.wait_for_function(
        f"window.bogieLab.continuation && window.bogieLab.continuation.job.id !== "
        f"{json.dumps(before)}"
    )
    started = page.evaluate("window.bogieLab.continuation.job")
    assert started["spec"]["params"] == {"preset": "gao2012", "overrides": {"k0": 2e7}}
    httpx2.post(f"{server.url}/api/v1/jobs/{started['id']}/cancel", timeout=10)


def test_an_attractor_map_draws_its_attractors_and_their_basins(
    page: Any, server: LiveServer, tmp_path: Path
) -> None:
    """View 14: an attractor map of gao2012 across its fold C: the attractors' resultant
    diagram (their points on Σ1 and R(Σ2), the document's) and under it their basin fractions
    (the document's), and the fractions of a speed with the unresolved share add up to one."""
    job = run_study(page, "attractors", v_start="70", v_end="90", dv="10", starts="12", budget="15")
    document = httpx2.get(f"{server.url}/api/v1/jobs/{job}/result", timeout=30).json()
    figure = page.evaluate("document.getElementById('study-plot').data")
    tracks = document["tracks"]
    names = [f"{t['name']}: {t['label']}" for t in tracks]
    assert [t["name"] for t in figure] == ["Σ1", "R(Σ2)", *names, "unresolved"]
    column = document["settings"]["keep"].index("yw1")
    for trace, key in zip(figure[:2], ("section1", "section2"), strict=True):
        points = [
            (r["speed"], p[column] * 1e3)
            for r in document["speeds"]
            for a in r["attractors"]
            for p in a[key]
        ]
        assert trace["x"] == [speed for speed, _ in points]
        assert trace["y"] == pytest.approx([value for _, value in points], rel=1e-12)
    for track, basin in zip(tracks, figure[2:], strict=False):
        assert basin["x"] == track["speeds"]
        assert basin["y"] == track["fractions"] and basin["yaxis"] == "y2"
    for record in document["speeds"]:
        shares = sum(a["fraction"] for a in record["attractors"])
        assert shares + record["unresolved"] / record["starts"] == pytest.approx(1.0)
    assert {t["label"] for t in tracks} >= {"stationary", "periodic 1/1, symmetric"}
    page.locator("#study-view").screenshot(path=str(tmp_path / "attractors.png"))


def test_a_basin_image_fills_in_with_the_attractor_of_each_cell(
    page: Any, server: LiveServer, tmp_path: Path
) -> None:
    """View 15: a basin image of gao2012 at 80 m/s, each cell the document's attractor, the
    colour bar naming them."""
    job = run_study(page, "basin", speed="80", resolution="6", budget="15")
    document = httpx2.get(f"{server.url}/api/v1/jobs/{job}/result", timeout=30).json()
    (heatmap,) = page.evaluate("document.getElementById('study-plot').data")
    names = [a["name"] for a in document["attractors"]]
    assert heatmap["x"] == pytest.approx(document["x"]["values"], rel=1e-12)
    assert heatmap["y"] == document["y"]["values"]
    expected = [[0 if c is None else names.index(c) + 1 for c in row] for row in document["cells"]]
    assert heatmap["z"] == expected
    labels = [f"{a['name']}: {a['label']}" for a in document["attractors"]]
    assert heatmap["colorbar"]["ticktext"] == ["unresolved", *labels]
    page.locator("#study-view").screenshot(path=str(tmp_path / "basin.png"))
