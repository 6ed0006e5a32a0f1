"""The dashboard in a real browser (Debian's chromium driven by Playwright) against a real
server: what it draws is what the API computed, it grows while a sweep runs, a click on a
point analyses that speed from the state the sweep left there, bad input is shown."""

from __future__ import annotations

import itertools
import json
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx2
import pytest

import tests.toy_study  # noqa: F401  (the server's plugin study, damping, here too)
from bogie import presets
from bogie.studies import registry
from bogie.studies.figure_style import OVERLAY_MEASURES
from bogie.studies.sweep import SweepResult
from tests.app.live import LiveServer

pytestmark = pytest.mark.slow
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
SMALL = {"v_start": "90", "v_end": "95", "dv": "0.5", "transient": "1", "record": "2"}


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    # With a study declared in one test module only: the page must offer it too.
    live = LiveServer(
        tmp_path_factory.mktemp("dashboard") / "jobs.sqlite", BOGIE_STUDIES="tests.toy_study"
    ).start()
    yield live
    live.stop()


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    if not Path(CHROMIUM).exists():
        pytest.fail("the browser tests need Debian's chromium: apt-get install -y chromium")
    with sync_playwright() as playwright:
        # WebGL without a GPU: chromium's software renderer (SwiftShader), which it may
        # otherwise refuse as unsafe for web content.
        args = ["--no-sandbox", "--enable-unsafe-swiftshader"]
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=args)
        yield browser
        browser.close()


@contextmanager
def opened(browser: Any, server: LiveServer) -> Iterator[tuple[Any, list[str]]]:
    """The dashboard in a new page, ready, with the errors its console and scripts report."""
    # Playwright's wait_for_function evaluates strings, which the page's CSP forbids; the CSP
    # itself is tested with a page that keeps it (test_the_page_runs_under_its_csp).
    page = browser.new_page(viewport={"width": 1400, "height": 1000}, bypass_csp=True)
    errors: list[str] = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    try:
        page.goto(server.url)
        page.wait_for_function("document.body.dataset.ready === 'true'", timeout=30_000)
        yield page, errors
    finally:
        page.close()


@pytest.fixture
def page(browser: Any, server: LiveServer) -> Iterator[Any]:
    with opened(browser, server) as (page, errors):
        yield page
    # The only console errors allowed are the 422s the bad-input test provokes.
    assert [e for e in errors if "422" not in e] == []


# Added to a page before its scripts run (by CDP, not subject to the CSP): every violation of
# the page's CSP, which a console listener does not see (a refused eval is no console error).
RECORD_CSP_VIOLATIONS = """window.cspViolations = [];
document.addEventListener('securitypolicyviolation', (e) => window.cspViolations.push(
  `${e.violatedDirective} refused ${e.blockedURI} at ${e.sourceFile}:${e.lineNumber}`));"""


def webgl_pixels(page: Any, plot: str) -> int:
    """How many pixels of the plot's WebGL canvas are drawn (not transparent)."""
    count: int = page.evaluate(
        """(plot) => {
        const canvas = document.querySelector(`#${plot} canvas.gl-canvas-context`);
        if (!canvas) return 0;
        const copy = document.createElement('canvas');
        [copy.width, copy.height] = [canvas.width, canvas.height];
        const context = copy.getContext('2d');
        context.drawImage(canvas, 0, 0);
        const rgba = context.getImageData(0, 0, copy.width, copy.height).data;
        let drawn = 0;
        for (let i = 3; i < rgba.length; i += 4) drawn += rgba[i] > 0;
        return drawn;
    }""",
        plot,
    )
    return count


def run_sweep(page: Any, **fields: str) -> None:
    for name, value in {**SMALL, **fields}.items():
        page.fill(f"input[name={name}]", value)
    page.click("#run-sweep")


def run_continuation(page: Any, max_points: int, timeout: float = 120_000) -> str:
    """Continue from the Hopf point of the form's bogie; its job's id once it has succeeded."""
    before = page.evaluate("window.bogieLab.continuation && window.bogieLab.continuation.job.id")
    page.fill("input[name=max_points]", str(max_points))
    page.fill("input[name=locus_step]", "5")
    page.click("#run-continuation")
    page.wait_for_function(
        f"window.bogieLab.continuation && window.bogieLab.continuation.job.id !== "
        f"{json.dumps(before)} && document.querySelector('#continuation-status')"
        ".textContent.includes('succeeded')",
        timeout=timeout,
    )
    return str(page.evaluate("window.bogieLab.continuation.job.id"))


def wait_status(page: Any, text: str, timeout: float = 120_000) -> None:
    page.wait_for_function(
        f"document.querySelector('#sweep-status').textContent.includes({text!r})", timeout=timeout
    )


def test_the_diagrams_show_what_the_api_computed(page: Any, server: LiveServer) -> None:
    assert page.title() == "bogie-lab"
    options = page.eval_on_selector_all("#preset option", "os => os.map(o => o.value)")
    assert options == presets.names()
    assert page.eval_on_selector("#preset", "s => s.value") == presets.DEFAULT
    run_sweep(page)
    wait_status(page, "succeeded")
    job_id = page.evaluate("window.bogieLab.sweep.id")
    document = httpx2.get(f"{server.url}/api/v1/jobs/{job_id}/result", timeout=30).json()
    result = SweepResult.from_dict(document)
    up = result.direction("up")
    assert len(up) == 11 and len(result.direction("down")) == 11
    drawn = page.evaluate("document.getElementById('resultant').data.map(t => [t.x, t.y])")
    # Trace 0: Sigma1 values; trace 1: R-images of the Sigma2 values, in mm.
    for trace, section, sign in ((0, "section1", 1.0), (1, "section2", -1.0)):
        x = [r.value for r in up for _ in getattr(r, section)[:, 0]]
        y = [sign * 1e3 * v for r in up for v in getattr(r, section)[:, 0]]
        assert drawn[trace][0] == x
        assert drawn[trace][1] == pytest.approx(y, rel=1e-12)
    assert len(page.evaluate("document.getElementById('hysteresis').data")) == 4
    rows = page.eval_on_selector_all(
        "#ranges tbody tr", "rs => rs.map(r => [...r.cells].map(c => c.textContent))"
    )
    expected = [
        [d, f"{a:.2f}", f"{b:.2f}", label]
        for d in ("up", "down")
        for a, b, label in result.ranges(d)
    ]
    assert rows == expected
    # The classification changes of the up sweep, marked above its points: the core's.
    marks = page.evaluate("document.getElementById('resultant').data[2]")
    assert marks["name"] == "classification changes"
    core = result.transitions()["up"]
    assert marks["x"] == [pytest.approx(0.5 * (t.before + t.after)) for t in core]
    assert [text.split(": ", 1)[1] for text in marks["text"]] == [t.label for t in core]
    assert page.eval_on_selector("#sweep-progress", "p => p.value") == 1


def test_the_diagram_grows_while_the_sweep_runs(page: Any) -> None:
    run_sweep(page, v_start="80", v_end="120", dv="0.05", transient="3", record="5")
    page.wait_for_function("window.bogieLab.records.length > 20", timeout=60_000)
    first = page.evaluate("document.getElementById('hysteresis').data[0].x.length")
    page.wait_for_function(
        f"document.getElementById('hysteresis').data[0].x.length > {first}", timeout=60_000
    )
    assert "of 1602 speeds" in page.inner_text("#sweep-status")  # 801 speeds, both ways
    page.click("#cancel-sweep")
    wait_status(page, "cancelled", timeout=30_000)
    count = page.evaluate("window.bogieLab.records.length")
    assert 20 < count < 1602 and page.is_hidden("#cancel-sweep")


def test_a_click_on_a_point_analyses_that_speed(page: Any, server: LiveServer) -> None:
    run_sweep(page)
    wait_status(page, "succeeded")
    point = page.evaluate("""() => {
        const gd = document.getElementById('resultant'), layout = gd._fullLayout;
        const trace = gd.data[1], i = trace.x.length - 1, box = gd.getBoundingClientRect();
        return {x: box.left + layout._size.l + layout.xaxis.d2p(trace.x[i]),
                y: box.top + layout._size.t + layout.yaxis.d2p(trace.y[i]),
                speed: trace.x[i], record: trace.customdata[i]};
    }""")
    page.mouse.move(point["x"], point["y"])
    page.mouse.click(point["x"], point["y"])
    page.wait_for_function(
        "document.getElementById('lyapunov').data !== undefined", timeout=120_000
    )
    assert page.inner_text("#analysis-title") == (
        f"Analysis at V = {point['speed']:g} m/s (up sweep)"
    )
    analysis = page.evaluate("window.bogieLab.analysis")
    assert analysis["speed"] == point["speed"]
    assert point["record"] == ["up", point["speed"]]  # a point names its record by speed
    record = page.evaluate(
        f"window.bogieLab.records.find(r => r.direction === 'up' && r.speed === "
        f"{point['record'][1]})"
    )
    assert analysis["settings"]["initial_state"] == record["final_state"]  # the sweep's state
    assert page.inner_text("#analysis-status") == analysis["classification"]["label"]
    legend = page.evaluate("document.getElementById('lyapunov').data.map(t => t.name)")
    exponents = analysis["lyapunov"]["exponents"]
    assert len(legend) == 3 and legend[0].startswith(f"λ1 = {exponents[0]:+.4f}")
    title = page.evaluate("document.getElementById('spectrum').layout.title.text")
    assert f"dominant {analysis['spectrum']['dominant_frequency']:.3f} Hz" in title
    phase = page.evaluate("document.getElementById('phase').data[0].y.length")
    assert phase == len(analysis["trajectory"]["yt"]) == 4001  # 20 s at 200 Hz, both ends
    page.select_option("#series-component", "dpst")
    series = page.evaluate("document.getElementById('series').data[0]")
    assert series["name"] == "dpst" and series["y"][5] == pytest.approx(
        1e3 * analysis["trajectory"]["dpst"][5]
    )
    # The settings beside the analysis: a bad one is refused naming its field, nothing runs;
    # good ones analyse the same point again with them.
    jobs = httpx2.get(f"{server.url}/api/v1/jobs", params={"limit": 500}, timeout=10).json()
    page.fill("#analysis-form input[name=record]", "0")
    page.click("#run-analysis")
    page.wait_for_function("document.querySelector('#analysis-errors').textContent !== ''")
    assert page.inner_text("#analysis-errors").startswith("record: ")
    again = httpx2.get(f"{server.url}/api/v1/jobs", params={"limit": 500}, timeout=10).json()
    assert len(again["jobs"]) == len(jobs["jobs"])
    page.fill("#analysis-form input[name=record]", "10")
    page.fill("#analysis-form input[name=lyapunov]", "2")
    page.click("#run-analysis")
    page.wait_for_function(
        "window.bogieLab.analysis.settings.record === 10 && "
        "document.getElementById('lyapunov').data.length === 2",
        timeout=120_000,
    )
    analysis = page.evaluate("window.bogieLab.analysis")
    assert analysis["speed"] == point["speed"] and len(analysis["lyapunov"]["exponents"]) == 2
    assert page.inner_text("#analysis-errors") == ""
    # The Lyapunov study from the same state: the Any study form filled with it, then run;
    # its document names the motion it averaged on.
    page.click("#lyapunov-study")
    assert page.input_value("#study-name") == "lyapunov"
    assert float(page.input_value("#study-options [data-option=speed]")) == point["speed"]
    given = page.input_value("#study-options [data-option=disturbance]").split(",")
    assert [float(item.split("=")[1]) for item in given] == record["final_state"]
    page.fill("#study-options [data-option=duration]", "10")
    page.click("#run-study")
    page.wait_for_function("window.bogieLab.study && window.bogieLab.study.end", timeout=120_000)
    job = page.evaluate("window.bogieLab.study.job.id")
    document = httpx2.get(f"{server.url}/api/v1/jobs/{job}/result", timeout=30).json()
    assert document["settings"]["initial_state"] == record["final_state"]
    assert document["classification"]["label"] == analysis["classification"]["label"]


def test_bad_input_is_shown_with_the_field_and_nothing_runs(page: Any, server: LiveServer) -> None:
    before = httpx2.get(f"{server.url}/api/v1/jobs", params={"limit": 500}, timeout=10).json()
    run_sweep(page, dv="0")
    page.wait_for_function("document.querySelector('#form-errors').textContent !== ''")
    assert page.inner_text("#form-errors") == "dv: Value error, dv must be non-zero"
    page.fill("textarea[name=overrides]", "mu=-1\nnot_a_parameter=3")
    run_sweep(page)
    page.wait_for_function("document.querySelector('#form-errors').textContent.includes('mu')")
    assert "not_a_parameter" in page.inner_text("#form-errors")
    after = httpx2.get(f"{server.url}/api/v1/jobs", params={"limit": 500}, timeout=10).json()
    assert len(after["jobs"]) == len(before["jobs"])


def test_an_error_names_the_field_for_every_kind_of_study(page: Any) -> None:
    """The service's error locations carry the study's kind after "body" (its requests are a
    union tagged by the kind): the page's lines name the field alone, for every kind."""
    kinds = page.evaluate("fetch('/api/v1/studies').then((r) => r.json())")
    names = [study["name"] for study in kinds["studies"]]
    assert len(names) >= 7
    lines = page.evaluate(
        """async (names) => {
            const { submitJob } = await import("/ui/api.js");
            const out = {};
            for (const kind of names) {
                try { await submitJob({ kind, no_such_field: 1 }); out[kind] = null; }
                catch (error) { out[kind] = error.lines(); }
            }
            return out;
        }""",
        names,
    )
    for kind in names:
        assert lines[kind] and "no_such_field: Extra inputs are not permitted" in lines[kind], (
            kind,
            lines[kind],
        )
        assert not any(line.startswith(f"{kind}.") for line in lines[kind]), lines[kind]


def test_a_recent_sweep_opens_again(page: Any) -> None:
    run_sweep(page)
    wait_status(page, "succeeded")
    job_id = page.evaluate("window.bogieLab.sweep.id")
    page.reload()
    page.wait_for_function("document.body.dataset.ready === 'true'")
    page.click(f"#jobs li[data-id='{job_id}']")
    wait_status(page, "succeeded")
    # The status names the finished job at once; its records come with the events.
    page.wait_for_function("window.bogieLab.records.length === 22", timeout=30_000)
    page.wait_for_selector(f"#jobs li.current[data-id='{job_id}']")  # marked in the list


def test_the_forms_follow_the_job_shown(page: Any, server: LiveServer) -> None:
    # Jobs of another bogie and range than the form's, opened by a link: "Run sweep" and
    # "Continue" must go on with what is on screen.
    sweep = {
        "kind": "sweep",
        "params": {"preset": "reference", "overrides": {"mu": 0.3}},
        **{"v_start": 80.0, "v_end": 81.0, "dv": 0.5, "direction": "down"},
        **{"transient": 1.0, "record": 1.0, "disturbance": {"yw1": 0.012}},
    }
    continuation = {
        "kind": "continuation",
        "params": {"preset": "reference", "overrides": {"mu": 0.3}},
        **{"v_min": 50.0, "v_max": 120.0, "max_points": 12, "locus_step": 10.0},
    }
    ids = [
        httpx2.post(f"{server.url}/api/v1/jobs", json=body, timeout=30).json()["id"]
        for body in (sweep, continuation)
    ]
    page.goto(f"{server.url}/#sweep={ids[0]}&continuation={ids[1]}")
    page.reload()
    page.wait_for_function("document.body.dataset.ready === 'true'")
    wait_status(page, "succeeded")
    form = page.evaluate("""() => Object.fromEntries(
        [...document.querySelectorAll('#sweep-form [name], #continuation-form [name]')]
            .map((e) => [e.name, e.value]))""")
    assert form["preset"] == "reference" and form["overrides"] == "mu=0.3"
    assert (form["v_start"], form["v_end"], form["dv"], form["direction"]) == (
        "80",
        "81",
        "0.5",
        "down",
    )
    assert form["disturbance"] == "yw1=0.012"
    assert (form["v_min"], form["v_max"], form["max_points"], form["locus_step"]) == (
        "50",
        "120",
        "12",
        "10",
    )
    # The editor reads the same parameters: mu edited.
    page.wait_for_function(
        "document.querySelector('#editor-table tr[data-name=mu] input').value === '0.3'"
    )


def test_a_continuation_draws_the_branch_the_locus_and_the_cycles(
    page: Any, server: LiveServer
) -> None:
    page.select_option("#preset", "reference")  # its small cycles fold at 85.03 m/s
    run_continuation(page, max_points=40)
    job_id = page.evaluate("window.bogieLab.continuation.job.id")
    result = httpx2.get(f"{server.url}/api/v1/jobs/{job_id}/result", timeout=30).json()
    hopf, orbits = result["hopf"], result["branch_periodic"]
    assert len(orbits) == 40 and len(result["branch_stationary"]) == 21
    branch = page.evaluate("document.getElementById('branch').data")
    marks = next(t for t in branch if t["name"] == "special points")
    assert marks["text"][0] == "A" and marks["x"][0] == hopf["value"]
    specials = [o for o in orbits if o["special"]]
    assert marks["text"][1:] == [o["special"]["label"] for o in specials]
    assert "F" in marks["text"]  # the fold of the small cycles
    assert result["settings"]["params"]["preset"] == "reference"
    drawn = [y for t in branch if t["name"].startswith("branch 0") for y in t["y"]]
    expected = [1e3 * o["max_abs_yw1"] for o in orbits]
    assert set(drawn) == set(expected)  # runs share their end points
    locus = page.evaluate("document.getElementById('locus').data")
    assert locus[0]["x"] == [p["critical"][0] for p in result["branch_stationary"]]
    assert locus[2]["y"] == [hopf["frequency"]]
    cycles = page.evaluate("document.getElementById('cycles').data")
    assert len(cycles) == 8 and cycles[0]["y"] == orbits[0]["orbit_dyw1"]
    # The table of special points: the document's, row for row.
    page.wait_for_function(
        "document.querySelectorAll('#special-points tbody tr').length > 0", timeout=30_000
    )
    table = page.eval_on_selector_all(
        "#special-points tbody tr", "rows => rows.map(r => [...r.cells].map(c => c.textContent))"
    )
    assert [(row[0], float(row[3])) for row in table] == [
        (p["label"], pytest.approx(p["speed"], abs=1e-6)) for p in result["special_points"]
    ]


def test_a_sweep_from_a_large_disturbance_lies_on_the_stable_branch_in_every_measure(
    page: Any,
) -> None:
    # View 12: reference's stable symmetric cycles at 79.5-82.5 m/s (below its Hopf point,
    # reached from 12 mm), under the continuation's branch, which is stable there.
    page.select_option("#preset", "reference")
    page.select_option("select[name=direction]", "up")
    page.fill("input[name=disturbance]", "yw1=0.012")
    run_sweep(page, v_start="79.5", v_end="82.5", dv="1", transient="5", record="3")
    wait_status(page, "succeeded")
    run_continuation(page, max_points=150)
    assert "the same parameters" in page.text_content("#overlay-status")
    measures = page.eval_on_selector_all("#overlay-measure option", "os => os.map(o => o.value)")
    assert measures == list(OVERLAY_MEASURES)  # (the core's, in figure_style)
    for measure in measures:
        page.select_option("#overlay-measure", measure)
        data = page.evaluate("document.getElementById('overlay').data")
        swept = [
            (x, y)
            for t in data
            if t["name"].startswith("sweep")
            for x, y in zip(t["x"], t["y"], strict=True)
        ]
        assert len(swept) >= 4, measure  # every speed periodic (yt, yw1: one point per cycle)
        stable = [
            t for t in data if t["name"].startswith("branch 0") and t["line"]["dash"] == "solid"
        ]
        for x, y in swept:
            # The stable branch through this speed: its segment around x, interpolated.
            near = [
                ya + (yb - ya) * (x - xa) / (xb - xa)
                for t in stable
                for xa, xb, ya, yb in zip(t["x"], t["x"][1:], t["y"], t["y"][1:], strict=False)
                if min(xa, xb) <= x <= max(xa, xb) and xa != xb
            ]
            assert near and min(abs(v - y) for v in near) < 0.01 * abs(y), (measure, x, y, near)


def test_the_branch_marks_its_special_points(page: Any) -> None:
    # View 1 (docs/figures.md) on a made-up tree: A, then the labels and branches the records
    # carry, each branch in runs of equal stability.
    def orbit(value: float, stable: bool, branch: int = 0, label: str | None = None) -> dict:
        special = None if label is None else {"label": label, "kind": "fold", "precision": 1e-9}
        return {
            "type": "orbit",
            "value": value,
            "stable": stable,
            "branch": branch,
            "special": special,
            "max_abs_yw1": value / 1e4,
            "period": 0.3,
        }

    records = [
        {"type": "hopf", "value": 85.0, "frequency": 17.0},
        {"type": "branch", "branch": 0, "kind": "first"},
        orbit(85.0, True),
        orbit(86.0, True, label="F"),
        orbit(80.0, False),
        orbit(77.0, False, label="C"),
        orbit(100.0, True),
        orbit(125.0, True, label="D"),
        orbit(130.0, False),
        {"type": "branch_end", "branch": 0},
        {"type": "branch", "branch": 1, "kind": "asymmetric"},
        orbit(125.0, True, 1),
        orbit(127.0, True, 1, "PD"),
        orbit(128.0, False, 1),
    ]
    figure = page.evaluate(
        "async (records) => (await import('/ui/views.js')).branchFigure(records)", records
    )
    marks = next(t for t in figure["data"] if t["name"] == "special points")
    assert list(zip(marks["text"], marks["x"], strict=True)) == [
        ("A", 85.0),
        ("F", 86.0),
        ("C", 77.0),
        ("D", 125.0),
        ("PD", 127.0),
    ]
    runs = [
        (t["name"], t["x"], t["line"]["dash"])
        for t in figure["data"]
        if t["name"].startswith("branch")
    ]
    assert runs == [
        ("branch 0 (first)", [85.0, 86.0, 80.0], "solid"),
        ("branch 0 (first)", [80.0, 77.0, 100.0], "dash"),
        ("branch 0 (first)", [100.0, 125.0, 130.0], "solid"),
        ("branch 0 (first)", [130.0], "dash"),
        ("branch 1 (asymmetric)", [125.0, 127.0, 128.0], "solid"),
        ("branch 1 (asymmetric)", [128.0], "dash"),
    ]
    # Drawn, no label covers another, even where points lie closer than a label's width
    # (on gao2012, C and G are 3.2 mm/s apart at one amplitude; F sits over C elsewhere).
    records[5:5] = [orbit(77.0032, False, label="G"), orbit(77.0061, False, label="F")]
    boxes = page.evaluate(
        """async (records) => {
            const { branchFigure } = await import('/ui/views.js');
            const figure = branchFigure(records);
            const div = document.createElement('div');
            div.style.width = '1000px';
            document.body.prepend(div);
            await Plotly.newPlot(div, figure.data, figure.layout);
            const boxes = [...div.querySelectorAll('.annotation-text-g')].map((g) => {
                const r = g.getBoundingClientRect();
                return [g.textContent, r.left, r.top, r.right, r.bottom];
            });
            div.remove();
            return boxes;
        }""",
        records,
    )
    assert sorted(b[0] for b in boxes) == sorted(["A", "F", "G", "F", "C", "D", "PD"])
    for one, other in itertools.combinations(boxes, 2):
        apart = one[3] <= other[1] or other[3] <= one[1] or one[4] <= other[2] or other[4] <= one[2]
        assert apart, (one, other)


def test_a_service_with_a_token_takes_it_from_the_page(
    browser: Any, tmp_path_factory: pytest.TempPathFactory
) -> None:
    server = LiveServer(
        tmp_path_factory.mktemp("token") / "jobs.sqlite",
        workers=1,
        BOGIE_TOKEN="s3cret-s3cret-s3cret",
    ).start()
    page = browser.new_page(bypass_csp=True)
    try:
        page.goto(server.url)
        page.wait_for_function("document.body.dataset.ready === 'true'", timeout=30_000)
        run_sweep(page)
        page.wait_for_function("document.querySelector('#form-errors').textContent !== ''")
        assert page.inner_text("#form-errors") == "this endpoint needs a bearer token"
        page.fill("#token", "s3cret-s3cret-s3cret")
        page.dispatch_event("#token", "change")
        run_sweep(page)
        # Reads are closed with a token: the stream comes through a ticket, the list after
        # the token was given.
        wait_status(page, "succeeded")
        assert page.evaluate("window.bogieLab.records.length") == 22
        page.wait_for_selector("#jobs li[data-id]")
    finally:
        page.close()
        server.stop()


def test_refined_records_sit_between_the_grid_speeds_of_their_path(page: Any) -> None:
    def record(speed: float, direction: str, index: int, refined: bool = False) -> dict:
        return {"speed": speed, "direction": direction, "index": index, "refined": refined}

    records = [
        record(1.0, "up", 0),
        record(2.0, "up", 1),
        record(1.75, "up", 0, True),
        record(1.5, "up", 0, True),
        record(2.0, "down", 0),
        record(1.0, "down", 1),
        record(1.5, "down", 0, True),
        record(1.25, "down", 0, True),
    ]
    order = page.evaluate(
        """async (records) => {
            const views = await import('/ui/views.js');
            return ['up', 'down'].map((d) => views.byDirection(records, d).map((r) => r.speed));
        }""",
        records,
    )
    assert order == [[1.0, 1.5, 1.75, 2.0], [2.0, 1.5, 1.25, 1.0]]


def test_the_forms_come_from_the_study_declarations(page: Any, server: LiveServer) -> None:
    studies = httpx2.get(f"{server.url}/api/v1/studies", timeout=30).json()["studies"]
    by_name = {s["name"]: s for s in studies}
    # Every study is offered, the test-only one too.
    offered = page.eval_on_selector_all("#study-name option", "os => os.map(o => o.value)")
    assert offered == list(by_name) and "damping" in offered
    # The hand-laid forms start from the declared values.
    for form, name in (("#sweep-form", "sweep"), ("#continuation-form", "continuation")):
        for option in by_name[name]["options"]:
            value = page.evaluate(
                f"(() => {{ const e = document.querySelector('{form}').elements"
                f"['{option['name']}']; return e ? e.value : null; }})()"
            )
            if value is not None:
                expected = option["example"]
                if isinstance(expected, int | float):
                    assert float(value) == expected, option["name"]
                elif isinstance(expected, dict):  # (named components: name=value, ...)
                    assert value == ",".join(f"{k}={v}" for k, v in expected.items())
                else:
                    assert value == ("" if expected is None else str(expected)), option["name"]
    # The generated form of a study: an input per option, and it runs.
    page.select_option("#study-name", "damping")
    pairs = "es => es.map(e => [e.dataset.option, e.value])"
    inputs = page.eval_on_selector_all("#study-options [data-option]", pairs)
    assert inputs == [["speed", "80"], ["count", "4"]]
    page.fill("#study-options [data-option=speed]", "90")
    page.select_option("#preset", "reference")
    page.click("#run-study")
    page.wait_for_function("window.bogieLab.study && window.bogieLab.study.end", timeout=60_000)
    shown = page.evaluate("JSON.parse(document.querySelector('#study-result').textContent)")
    assert shown["format"] == "test.damping" and shown["records"][0]["damping"][0] < 0
    assert shown["settings"]["params"]["preset"] == "reference"
    page.screenshot(path=str(Path(server.database).with_name("any-study.png")))


@pytest.mark.parametrize("webgl", [True, False], ids=["webgl", "no-webgl"])
def test_the_page_runs_under_its_csp(browser: Any, server: LiveServer, webgl: bool) -> None:
    """Scripts from the service only, no eval, no framing: the page, its plots and a sweep
    work with the Content-Security-Policy enforced, none of it refused; the resultant diagram
    draws its points with WebGL (Plotly's strict bundle: no code generation), and in a browser
    without WebGL (no GPU, no software renderer) as SVG."""
    import time

    own = (
        None
        if webgl
        else browser.browser_type.launch(
            executable_path=CHROMIUM,
            args=["--no-sandbox", "--disable-gpu", "--disable-software-rasterizer"],
        )
    )
    page = (own or browser).new_page(viewport={"width": 1400, "height": 1000})
    page.add_init_script(RECORD_CSP_VIOLATIONS)
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda error: errors.append(str(error)))
    try:
        response = page.goto(server.url)
        assert "frame-ancestors 'none'" in response.headers["content-security-policy"]

        def until(expression: str, timeout: float = 60.0) -> None:
            deadline = time.monotonic() + timeout
            while not page.evaluate(expression):  # (CDP evaluation: not subject to the CSP)
                assert time.monotonic() < deadline, expression
                time.sleep(0.1)

        until("document.body.dataset.ready === 'true'")
        run_sweep(page)
        until("document.querySelector('#sweep-status').textContent.includes('succeeded')")
        until("(document.getElementById('resultant').data || []).some((t) => t.x.length > 0)")
        types = page.evaluate("document.getElementById('resultant')._fullData.map(t => t.type)")
        assert page.evaluate("document.querySelectorAll('.no-webgl').length") == 0
        if webgl:
            assert types == ["scattergl", "scattergl", "scatter"]
            until("document.querySelectorAll('#resultant canvas.gl-canvas-context').length === 1")
            assert webgl_pixels(page, "resultant") > 100
        else:
            assert types == ["scatter", "scatter", "scatter"]
            assert page.evaluate("document.querySelectorAll('#resultant .point').length") > 100
        assert page.evaluate("window.cspViolations") == [] and errors == []
    finally:
        page.close()
        if own is not None:
            own.close()


def test_the_api_page_renders_offline_under_its_csp(browser: Any, server: LiveServer) -> None:
    """/docs: Swagger UI from the installed package (it must read OpenAPI 3.1) draws every
    operation, with the CSP enforced and no request leaving the service."""
    import time

    page = browser.new_page()
    errors: list[str] = []
    outside: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on(
        "request",
        lambda r: outside.append(r.url) if not r.url.startswith((server.url, "data:")) else None,
    )
    try:
        page.goto(f"{server.url}/docs")
        deadline = time.monotonic() + 30
        while page.evaluate("document.querySelectorAll('.opblock').length") < 10:
            assert time.monotonic() < deadline, page.content()[:2000]
            time.sleep(0.1)
        assert errors == [] and outside == []
    finally:
        page.close()


# The page's forms of a study, by the study: laid out from the hints of its options.
LAID_OUT = {
    "sweep": "#sweep-options",
    "continuation": "#continuation-options",
    "analysis": "#analysis-options",
}


def test_the_forms_are_laid_out_from_the_studies_declarations(
    page: Any, server: LiveServer
) -> None:
    """Each form on the page is its study's options with layout hints, in their order, in
    rows by their hint: the hint's label, the words of its choices, the value it starts from
    (the hint's, else the option's example), as GET /api/v1/studies serves them."""
    studies = httpx2.get(f"{server.url}/api/v1/studies", timeout=10).json()["studies"]
    declared = {s["name"]: s for s in studies}
    for name, container in LAID_OUT.items():
        hinted = [o for o in declared[name]["options"] if "x-form" in o["schema"]]
        assert hinted, name
        drawn = page.eval_on_selector_all(
            f"{container} .row",
            """rows => rows.map(row => [...row.querySelectorAll('label')].map(label => {
                const input = label.querySelector('[data-option]');
                return {label: label.firstChild.textContent.trim(), name: input.name,
                        value: input.value, words: input.tagName === 'SELECT'
                        ? [...input.options].map(o => [o.value, o.text]) : null};
            }))""",
        )
        rows: dict[int, list[dict[str, Any]]] = {}
        for option in hinted:
            hints = option["schema"]["x-form"]
            start = hints.get("start", option["example"])
            value = (
                ",".join(f"{k}={v}" for k, v in start.items())
                if isinstance(start, dict)
                else ""
                if start is None
                else f"{start:g}"
                if isinstance(start, float)
                else str(start)
            )
            choices = hints.get("choices")
            rows.setdefault(hints["row"], []).append(
                {
                    "label": hints["label"],
                    "name": option["name"],
                    "value": value,
                    "words": None if choices is None else [list(c) for c in choices.items()],
                }
            )
        assert drawn == [rows[row] for row in sorted(rows)], name


def _read_back(kind: str, text: str) -> Any:
    """An input's text as the page's forms read it (forms.js ``read``)."""
    if kind == "number":
        return float(text)
    if kind == "names":
        return [name for name in text.split(",") if name]
    if kind == "assignments":
        pairs = [item.split("=") for item in text.split(",") if item]
        return {name: float(value) for name, value in pairs}
    if kind == "json":
        return json.loads(text) if text else None
    return text


def test_every_study_s_form_starts_from_the_model_s_defaults_within_its_bounds(
    page: Any,
) -> None:
    """The Any study form of every study, as chromium shows it: an input per option of the
    study's options model, starting from its example (where it has none, its default), an
    optional one showing its default, a number bounded as the model bounds it."""
    names = page.eval_on_selector_all("#study-name option", "os => os.map(o => o.value)")
    assert names == list(registry.studies())
    for name in names:
        study = registry.get(name)
        page.select_option("#study-name", name)
        shown = page.eval_on_selector_all(
            "#study-options [data-option]",
            """inputs => inputs.map(i => ({name: i.dataset.option, kind: i.dataset.kind,
                value: i.type === 'checkbox' ? i.checked : i.value, placeholder: i.placeholder,
                min: i.min, max: i.max}))""",
        )
        fields = {k: v for k, v in study.options.model_fields.items() if k != "params"}
        assert [s["name"] for s in shown] == list(fields), name
        properties = study.options.model_json_schema()["properties"]
        for entry in shown:
            field, schema = fields[entry["name"]], properties[entry["name"]]
            default = None if field.is_required() else field.get_default(call_default_factory=True)
            expected = json.loads(json.dumps(schema.get("example", default)))
            if entry["kind"] == "flag":
                assert entry["value"] is bool(expected), (name, entry)
            elif expected is not None:
                assert _read_back(entry["kind"], entry["value"]) == expected, (name, entry)
            if not field.is_required() and entry["kind"] != "flag":  # (its default shown)
                default = json.loads(json.dumps(default))
                assert (
                    entry["placeholder"] == "none"
                    if default is None
                    else (_read_back(entry["kind"], entry["placeholder"]) == default)
                ), (name, entry)
            if entry["kind"] == "number":
                bounds = next((s for s in schema.get("anyOf", [schema]) if "type" in s), schema)
                for end, key in (("min", "minimum"), ("max", "maximum")):
                    drawn = float(entry[end]) if entry[end] else None
                    assert drawn == bounds.get(key), (name, entry, end)
