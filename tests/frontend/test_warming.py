"""The page on a first start (an empty numba cache): it says that the compiled kernels are being
prepared, with their progress, while the health check says they warm up, and the message goes
once they are ready; a sweep submitted meanwhile runs then."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.app.live import LiveServer
from tests.frontend.test_dashboard import CHROMIUM, run_sweep, wait_status

pytestmark = pytest.mark.slow  # the kernels are compiled: some 20 s of two cores


@pytest.fixture
def cold_server(tmp_path: Path) -> Iterator[LiveServer]:
    live = LiveServer(tmp_path / "jobs.sqlite", NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    yield live.start()
    live.stop()


def test_the_page_says_the_kernels_are_prepared_until_they_are(cold_server: LiveServer) -> None:
    from playwright.sync_api import sync_playwright

    if not Path(CHROMIUM).exists():
        pytest.fail("the browser tests need Debian's chromium: apt-get install -y chromium")
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1400, "height": 1000}, bypass_csp=True)
        errors: list[str] = []
        page.on("pageerror", lambda error: errors.append(str(error)))
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        try:
            page.goto(cold_server.url)
            page.wait_for_selector("#kernels-warming", state="visible", timeout=30_000)
            text = page.inner_text("#kernels-warming")
            assert "Preparing the compiled kernels, first start only" in text
            assert " s so far, " in text and " groups ready" in text
            assert "15 s" not in text  # (measured, never guessed)
            page.wait_for_function("document.body.dataset.ready === 'true'", timeout=30_000)
            run_sweep(page)  # submitted while the kernels warm up: it waits, then runs
            page.wait_for_selector("#kernels-warming", state="hidden", timeout=600_000)
            health: dict[str, Any] = page.evaluate("fetch('/api/v1/health').then(r => r.json())")
            assert health["kernels"]["state"] == "ready"
            wait_status(page, "succeeded")
            assert errors == []
        finally:
            browser.close()
