"""The ten-minute tutorial (docs/getting-started.md) done in a real browser, step by step as it
reads: every control it names by its label is on the page, and each section's step gives what
the text says it gives (a coarse speed grid keeps it short)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import httpx2
import pytest

from bogie import presets
from tests.app.live import LiveServer
from tests.frontend.test_dashboard import (
    browser,
    page,
    run_continuation,
    run_sweep,
    server,
    wait_status,
)
from tests.frontend.test_views import click_last_point, download, wait_analysis

pytestmark = pytest.mark.slow
__all__ = ["browser", "page", "server"]  # the fixtures, shared with test_dashboard.py
TUTORIAL = Path(__file__).parents[2] / "docs" / "getting-started.md"
# The controls the tutorial names, by the label the page shows.
CONTROLS = (
    "Speed sweep",
    "start from",
    "Run sweep",
    "refine [m/s]",
    "Analyse again",
    "Lyapunov study from this state",
    "Continuation",
    "new branches at",
    "Continue",
    "Save",
    "Export JSON",
    "import JSON",
    "Any study",
)


def test_every_control_the_tutorial_names_is_on_the_page(page: Any) -> None:
    text = " ".join(TUTORIAL.read_text().split())
    shown = " ".join(page.evaluate("document.body.textContent").split())  # (folded panels too)
    for label in CONTROLS:
        assert f'"{label}"' in text, label  # (named in quotes, as the tutorial names them)
        assert label in shown, label


def test_the_tutorial_step_by_step(page: Any, server: LiveServer, tmp_path: Path) -> None:
    # Run a sweep: gao2012 by default, up and down from a 12 mm start; the diagrams and the
    # classification by speed come.
    assert page.eval_on_selector("#preset", "s => s.value") == presets.DEFAULT == "gao2012"
    page.select_option("select[name=direction]", "both")
    page.fill("input[name=disturbance]", "yw1=0.012")
    run_sweep(page, v_start="60", v_end="130", dv="10", transient="3", record="5")
    wait_status(page, "succeeded")
    sweep = page.evaluate("window.bogieLab.sweep.id")
    rows = page.eval_on_selector_all("#ranges tbody tr", "rs => rs.length")
    assert rows >= 2  # (stationary, then hunting, at least)
    for plot in ("resultant", "hysteresis", "sections"):
        assert page.evaluate(f"document.getElementById('{plot}').data.length") >= 2, plot
    # Analyse one speed: a click on a point analyses it from the state the sweep left there.
    point = click_last_point(page)
    wait_analysis(page)
    analysis = page.evaluate("window.bogieLab.analysis")
    assert analysis["speed"] == point["speed"]
    for plot in ("phase", "poincare", "spectrum", "lyapunov", "series"):
        assert page.evaluate(f"document.getElementById('{plot}').data.length") >= 1, plot
    # Continue from the Hopf point: the tree with its special points, the table when it ends,
    # and the sweep under the branches in one picture.
    # (to just above D, without the branches born there: a short continuation)
    page.fill("#continuation-form input[name=v_min]", "60")
    page.fill("#continuation-form input[name=v_max]", "127")
    page.select_option("#continuation-form select[name=switch]", "none")
    run_continuation(page, max_points=300, timeout=480_000)
    page.wait_for_function("document.querySelectorAll('#special-points tbody tr').length > 0")
    kinds = page.eval_on_selector_all(
        "#special-points tbody tr", "rs => rs.map(r => r.cells[0].textContent)"
    )
    assert {"C", "D"} <= set(kinds), kinds
    assert page.evaluate("document.getElementById('overlay').data.length") >= 3
    # Compare two bogies: a second sweep with mu=0.3, the first ticked; the legend names mu.
    page.fill("textarea[name=overrides]", "mu=0.3")
    run_sweep(page, v_start="60", v_end="130", dv="10", transient="3", record="5")
    page.wait_for_function(f"window.bogieLab.sweep.id !== {sweep!r}")
    wait_status(page, "succeeded")
    page.check(f"#jobs li[data-id='{sweep}'] input.compare")
    page.wait_for_function(
        "document.getElementById('resultant').layout.legend?.title?.text === 'what differs: mu'",
        timeout=30_000,
    )
    names = page.evaluate("document.getElementById('resultant').data.map(t => t.name)")
    assert names[0].startswith("mu=0.3") and any(n.startswith("mu=0.15") for n in names)
    # Export: the JSON and CSV buttons save the result as the API serves it; the address holds
    # the view.
    shown = page.evaluate("window.bogieLab.sweep.id")
    base = f"{server.url}/api/v1/jobs/{shown}/result"
    for format, query in (("json", {}), ("csv", {"format": "csv"})):
        data = download(page, lambda f=format: page.click(f"#sweep-view [data-result={f}]"))
        assert data == httpx2.get(base, params=query, timeout=30).content, format
    assert re.search(rf"sweep={shown}\b", page.url) and f"compare={sweep}" in page.url
    page.screenshot(path=str(tmp_path / "tutorial.png"), full_page=True)
