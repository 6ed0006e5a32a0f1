"""The bearer token on mutating endpoints (and on reads: closed by default with a token, open
on request), and CORS."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from tests.app.conftest import settings_client

SWEEP = {"kind": "sweep", "v_start": 90.0, "v_end": 90.0, "dv": 0.5, "transient": 0.5,
         "record": 0.5}  # fmt: skip
GOOD = {"Authorization": "Bearer s3cret-s3cret-s3cret"}


@pytest.fixture
def open_reads(tmp_path: Path) -> Iterator[TestClient]:
    with settings_client(tmp_path, token="s3cret-s3cret-s3cret", open_reads=True) as client:
        yield client


@pytest.fixture
def closed_reads(tmp_path: Path) -> Iterator[TestClient]:
    with settings_client(tmp_path, token="s3cret-s3cret-s3cret") as client:
        yield client


def test_mutations_need_the_token(open_reads: TestClient) -> None:
    missing = open_reads.post("/api/v1/jobs", json=SWEEP)
    assert missing.status_code == 401 and missing.headers["www-authenticate"] == "Bearer"
    wrong = open_reads.post("/api/v1/jobs", json=SWEEP, headers={"Authorization": "Bearer no"})
    assert wrong.status_code == 403
    assert open_reads.get("/api/v1/jobs").json()["jobs"] == []  # nothing was created
    job = open_reads.post("/api/v1/jobs", json=SWEEP, headers=GOOD).json()
    assert open_reads.delete(f"/api/v1/jobs/{job['id']}").status_code == 401
    assert open_reads.post(f"/api/v1/jobs/{job['id']}/resume").status_code == 401
    # Reads are open.
    assert open_reads.get(f"/api/v1/jobs/{job['id']}").status_code == 200
    assert open_reads.get("/api/v1/presets").status_code == 200


def test_closed_reads_need_the_token_too(closed_reads: TestClient) -> None:
    for path in ("/api/v1/jobs", f"/api/v1/jobs/{'0' * 32}", f"/api/v1/jobs/{'0' * 32}/events",
                 f"/api/v1/jobs/{'0' * 32}/result"):  # fmt: skip
        assert closed_reads.get(path).status_code == 401, path
        assert closed_reads.get(path, headers={"Authorization": "Bearer x"}).status_code == 403
    assert closed_reads.get("/api/v1/jobs", headers=GOOD).status_code == 200
    assert closed_reads.get("/api/v1/health").status_code == 200  # liveness stays open


def test_no_token_configured_means_open(serial_client: TestClient) -> None:
    assert serial_client.post("/api/v1/jobs", json=SWEEP).status_code == 201


def test_cors_is_off_by_default_and_configurable(tmp_path: Path,
                                                 serial_client: TestClient) -> None:  # fmt: skip
    origin = {"Origin": "https://example.org"}
    assert (
        "access-control-allow-origin"
        not in serial_client.get("/api/v1/health", headers=origin).headers
    )
    with settings_client(tmp_path, cors_origins=["https://example.org"]) as client:
        allowed = client.get("/api/v1/health", headers=origin)
        assert allowed.headers["access-control-allow-origin"] == "https://example.org"
        other = client.get("/api/v1/health", headers={"Origin": "https://evil.example"})
        assert "access-control-allow-origin" not in other.headers
