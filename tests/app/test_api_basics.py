"""Health, presets, settings and the error mapping of the app factory (in-process client)."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import plotly.offline
import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from app.settings import load_settings
from bogie import presets
from tests.app.conftest import BASE_URL


@pytest.fixture
def client(tmp_path: Path) -> TestClient:
    return TestClient(
        create_app(load_settings(database=tmp_path / "jobs.sqlite", workers=1)), base_url=BASE_URL
    )


def test_health(client: TestClient) -> None:
    with client:  # the service started (the check writes to its store)
        response = client.get("/api/v1/health")
    assert response.status_code == 200 and response.json()["status"] == "ok"


def test_presets_with_units(client: TestClient) -> None:
    with client:  # the service started (the user presets are in its store)
        listed = client.get("/api/v1/presets").json()
        data = client.get("/api/v1/presets/reference").json()
    assert listed == {"presets": presets.names(), "default": presets.DEFAULT, "user": []}
    assert presets.DEFAULT in presets.names()
    assert data["values"] == presets.get("reference").model_dump() and data["user"] is False
    assert data["units"]["mw"] == "kg" and "flange clearance" in data["descriptions"]["eta"]


def test_unknown_preset_is_404(client: TestClient) -> None:
    with client:
        response = client.get("/api/v1/presets/nope")
    assert response.status_code == 404 and "unknown preset 'nope'" in response.json()["detail"]


def test_openapi_schema_is_served(client: TestClient) -> None:
    schema = client.get("/openapi.json").json()
    assert "/api/v1/presets/{name}" in schema["paths"]
    assert client.get("/docs").status_code == 200


def test_settings_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("BOGIE_WORKERS", "3")
    monkeypatch.setenv("BOGIE_TOKEN", "secret-of-16-chars")
    settings = load_settings()
    assert settings.workers == 3 and settings.token == "secret-of-16-chars"
    with pytest.raises(ValueError, match="workers"):
        load_settings(workers=0)


def test_the_dashboard_and_its_files_are_served(client: TestClient) -> None:
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    for path in ("/ui/dashboard.js", "/ui/views.js", "/ui/api.js", "/ui/style.css"):
        assert client.get(path).status_code == 200, path
        assert path in page.text or path.endswith(("views.js", "api.js"))
    plotly_js = client.get("/vendor/plotly.min.js")
    assert plotly_js.status_code == 200 and len(plotly_js.content) > 1_000_000
    assert client.get("/ui/../app/settings.py").status_code == 404


def test_the_page_gets_the_vendored_strict_plotly(client: TestClient) -> None:
    """The page's Plotly.js is the strict bundle that scripts/vendor_plotly.py recorded (its
    WebGL traces draw under the page's CSP), of the same major version as the plotly.js of
    the pip package (the CLI's pages), so that a figure means the same in both."""
    vendor = Path(__file__).resolve().parents[2] / "frontend" / "vendor"
    record = json.loads((vendor / "plotly-strict.json").read_text())
    served = client.get("/vendor/plotly.min.js")
    assert served.status_code == 200 and served.headers["content-type"].startswith(
        "text/javascript")  # fmt: skip
    assert hashlib.sha256(served.content).hexdigest() == record["sha256"]
    # Revalidated at every load (a new bundle reaches every browser), not sent twice.
    assert served.headers["cache-control"] == "no-cache"
    assert served.headers["etag"] == f'"{record["sha256"]}"'
    again = client.get("/vendor/plotly.min.js", headers={"If-None-Match": served.headers["etag"]})
    assert again.status_code == 304 and again.content == b""
    other = client.get("/vendor/plotly.min.js", headers={"If-None-Match": '"an older one"'})
    assert other.status_code == 200 and other.content == served.content
    banner = re.match(rb"/\*\*\n\* plotly\.js \(strict - minified\) v(\S+)\n", served.content)
    assert banner is not None and banner[1].decode() == record["version"]
    assert (vendor / "LICENSE").read_text().startswith("MIT License")
    pip_major = plotly.offline.get_plotlyjs_version().split(".")[0]
    assert record["version"].split(".")[0] == pip_major, (
        f"the pip package's plotly.js is {plotly.offline.get_plotlyjs_version()}: "
        "run scripts/vendor_plotly.py --version of that major"
    )
