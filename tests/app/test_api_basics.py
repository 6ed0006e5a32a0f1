"""Health, presets, settings and the error mapping of the app factory (in-process client)."""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import jsonschema_rs  # (schemathesis's validator)
import plotly.offline
import pytest
from fastapi.testclient import TestClient

from app.api.errors import InvalidPublic
from app.jobs.store import InMemoryJobStore
from app.main import create_app
from app.settings import load_settings
from bogie import ParameterError, presets
from bogie.dynamics.executors import SerialExecutor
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
        "text/javascript"
    )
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


TOKEN = "a-token-of-20-chars!"


def error_answers(client: TestClient, method: str, path: str) -> Iterator[Any]:
    """Answers of one operation to requests that go wrong: no token, a wrong one, and with the
    token an unknown or malformed id or name, a body that is no request, a bad query."""
    good = {"Authorization": f"Bearer {TOKEN}"}
    unknown = path.replace("{job_id}", "0" * 32).replace("{name}", "nope")
    malformed = path.replace("{job_id}", "not-an-id").replace("{name}", "x" * 100)
    yield client.request(method, unknown)
    yield client.request(method, unknown, headers={"Authorization": "Bearer wrong"})
    yield client.request(method, unknown, headers=good)
    yield client.request(method, malformed, headers=good)
    yield client.request(method, unknown, headers=good, json=[1, "two"])
    yield client.request(method, unknown, headers=good, params={"limit": "-1", "after": "x"})
    yield client.request(method, unknown, headers={**good, "Host": "elsewhere.example"})


def test_every_error_answer_is_declared_and_matches_its_schema(tmp_path: Path) -> None:
    """Each operation of the schema, sent requests that go wrong: each answer's status is one
    the operation declares, and its body is the error model declared for that status."""
    app = create_app(
        load_settings(
            database=tmp_path / "jobs.sqlite", workers=1, token=TOKEN, auth_failures_per_minute=1000
        ),
        store=InMemoryJobStore(),
        executor=SerialExecutor(),
    )
    seen: set[int] = set()
    with TestClient(app, base_url=BASE_URL) as client:
        schema = client.get("/openapi.json").json()
        for path, operations in schema["paths"].items():
            for method, operation in operations.items():
                for answer in error_answers(client, method.upper(), path):
                    if answer.status_code < 400:
                        continue
                    seen.add(answer.status_code)
                    declared = operation["responses"].get(str(answer.status_code))
                    assert declared is not None, (method, path, answer.status_code, answer.text)
                    body = declared["content"]["application/json"]["schema"]
                    body = {**body, "components": schema["components"]}  # (for its $ref)
                    jsonschema_rs.validate(body, answer.json())
    assert seen >= {400, 401, 403, 404, 422}


def test_a_core_input_error_is_a_422_of_fields(
    serial_client: TestClient, monkeypatch: pytest.MonkeyPatch
) -> None:
    """An input error the core finds past the request's validation (a ParameterError) is a 422
    in the same body as the others: the request, as one bad field."""
    from app.jobs.service import JobService

    def refuse(self: JobService, kind: str, options: Any, cost: Any = None) -> Any:
        raise ParameterError("kpy: a spring of this stiffness cannot hold the bogie")

    monkeypatch.setattr(JobService, "submit", refuse)
    sweep = {"kind": "sweep", "v_start": 90.0, "v_end": 90.0, "dv": 0.5}
    answer = serial_client.post("/api/v1/jobs", json=sweep)
    assert answer.status_code == 422
    (error,) = InvalidPublic.model_validate(answer.json()).detail
    assert error.loc == ["body"] and "cannot hold the bogie" in error.msg
