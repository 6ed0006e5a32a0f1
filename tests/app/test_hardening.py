"""What a hostile or careless client may try, one test each: CPU time, output size, results
written by record and kept, lone surrogates, closed reads and stream tickets, stream and
submission limits, physical ranges and cross-field checks, security headers and no CDN, the
Host header, tokens; bodies of many bad keys, requests without the token, clients slow to send
their headers, a server at its connection limit."""

from __future__ import annotations

import json
import socket
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from app.settings import load_settings
from bogie.studies import registry
from tests.app.conftest import read_events, settings_client
from tests.app.live import LiveServer

TOKEN = "a-token-of-20-chars!"
GOOD = {"Authorization": f"Bearer {TOKEN}"}
SWEEP = {
    "kind": "sweep",
    "v_start": 90.0,
    "v_end": 90.0,
    "dv": 0.5,
    "transient": 0.5,
    "record": 0.5,
}


@pytest.fixture
def guarded(tmp_path: Path) -> Iterator[TestClient]:
    with settings_client(tmp_path, token=TOKEN) as c:
        yield c


def post_raw(c: TestClient, body: Any) -> Any:
    # json.dumps writes a lone surrogate as the escape \udfff: valid JSON, not valid UTF-8.
    return c.post(
        "/api/v1/jobs", content=json.dumps(body), headers={"content-type": "application/json"}
    )


SURROGATE = "\udfff"


def hostile_bodies() -> Iterator[tuple[str, Any]]:
    """Lone surrogates and huge numbers in every place a request has one."""
    yield "kind", {"kind": SURROGATE}
    for name, study in registry.studies().items():
        yield f"{name} preset", {"kind": name, "params": {"preset": SURROGATE}}
        yield f"{name} override key", {"kind": name, "params": {"overrides": {SURROGATE: 1}}}
        yield f"{name} huge override", {"kind": name, "params": {"overrides": {"mu": 1e308}}}
        yield f"{name} reserved name", {"kind": name, "params": {"values": {"self": 1}}}
        yield f"{name} field name", {"kind": name, SURROGATE: 1}
        for field in study.options.model_fields:
            if field != "params":
                yield f"{name}.{field} text", {"kind": name, field: SURROGATE}
                yield f"{name}.{field} huge", {"kind": name, field: 1e308}
                yield f"{name}.{field} -huge", {"kind": name, field: -1e308}


def test_hostile_text_and_numbers_get_4xx_never_5xx(serial_client: TestClient) -> None:
    cases = list(hostile_bodies())
    assert len(cases) > 100
    for what, body in cases:
        response = post_raw(serial_client, body)
        assert response.status_code in (201, 413, 422), (what, response.status_code)
        response.json()  # a JSON answer (the surrogate escaped), not a traceback
    (first,) = post_raw(serial_client, {"kind": SURROGATE}).json()["detail"]
    assert first["loc"] == ["body"] and "input" not in first  # (the input is not repeated)
    # The presets' routes take parameter sets too ("self" once made BogieParams a TypeError).
    for values in ({"self": 1}, {SURROGATE: 1}, {"mu": 1e308}):
        for path, body in (
            ("/api/v1/presets/check", {"values": values}),
            ("/api/v1/presets", {"name": "x", "values": values}),
        ):
            answer = serial_client.post(
                path, content=json.dumps(body), headers={"content-type": "application/json"}
            )
            assert answer.status_code == 422, (path, values, answer.text)


def test_reads_are_closed_with_a_token_and_streams_open_with_a_ticket(
    guarded: TestClient,
) -> None:
    job = guarded.post("/api/v1/jobs", json=SWEEP, headers=GOOD).json()
    events = f"/api/v1/jobs/{job['id']}/events"
    for path in ("/api/v1/jobs", f"/api/v1/jobs/{job['id']}", events):
        assert guarded.get(path).status_code == 401, path
    assert guarded.post(f"/api/v1/jobs/{job['id']}/ticket").status_code == 401
    ticket = guarded.post(f"/api/v1/jobs/{job['id']}/ticket", headers=GOOD).json()["ticket"]
    end = read_events(guarded, job["id"], ticket=ticket)
    assert end[-1]["event"] == "end" and end[-1]["data"]["status"] == "succeeded"
    # A ticket opens its own job's stream only, and not once expired or altered.
    other = guarded.post("/api/v1/jobs", json=SWEEP, headers=GOOD).json()
    assert (
        guarded.get(f"/api/v1/jobs/{other['id']}/events", params={"ticket": ticket}).status_code
        == 403
    )
    expires, _, signature = ticket.partition(".")
    forged = f"{int(expires) + 3600}.{signature}"
    assert guarded.get(events, params={"ticket": forged}).status_code == 403
    from app.api.deps import make_ticket

    stale = make_ticket(guarded.app.state.settings, job["id"], now=time.time() - 3600)
    assert guarded.get(events, params={"ticket": stale}).status_code == 403
    # The presets, the studies and the liveness check stay open.
    for path in ("/api/v1/presets", "/api/v1/studies", "/api/v1/health"):
        assert guarded.get(path).status_code == 200, path


def test_physical_ranges_and_cross_field_checks(serial_client: TestClient) -> None:
    cases = [
        ({**SWEEP, "params": {"overrides": {"mu": 1e308}}}, "mu", "allowed: > 0 and <= 1e+12"),
        ({**SWEEP, "v_start": 0.001, "v_end": 0.021, "dv": 1e-6}, "v_start", "greater than or"),
        (
            {"kind": "lyapunov", "speed": 100, "duration": 1.0, "interval": 2.0},
            "interval",
            "must not exceed duration",
        ),
        (
            {"kind": "analysis", "speed": 100, "record": 1.0, "interval": 2.0, "lyapunov": 2},
            "analysis",
            "must not exceed record",
        ),
        (
            {
                "kind": "calibration",
                "unknowns": [{"name": "kpy", "low": -1e308, "high": 1e308}],
                "targets": [{"quantity": "hopf_speed", "value": 80}],
            },
            "calibration",
            "physical range",
        ),
    ]
    for body, field, words in cases:
        response = serial_client.post("/api/v1/jobs", json=body)
        assert response.status_code == 422, (body, response.text)
        text = json.dumps(response.json()["detail"])
        assert field in text and words in text, (body, text)
    # A body streamed in chunks past the limit is 413, as a declared one is.
    chunks = (b"x" * 100_000 for _ in range(20))
    response = serial_client.post(
        "/api/v1/jobs", content=chunks, headers={"content-type": "application/json"}
    )
    assert response.status_code == 413


def test_security_headers_and_no_cdn(serial_client: TestClient) -> None:
    for path in ("/", "/api/v1/health", "/docs"):
        headers = serial_client.get(path).headers
        assert "frame-ancestors 'none'" in headers["content-security-policy"], path
        assert headers["x-content-type-options"] == "nosniff"
        assert headers["referrer-policy"] == "same-origin"
    page = serial_client.get("/docs").text
    assert "cdn" not in page.lower() and "/vendor/swagger-ui/swagger-ui-bundle.js" in page
    assert serial_client.get("/vendor/swagger-ui/swagger-ui-bundle.js").status_code == 200


def test_the_host_header_is_checked(serial_client: TestClient, tmp_path: Path) -> None:
    assert (
        serial_client.get("/api/v1/health", headers={"Host": "attacker.example"}).status_code == 400
    )
    assert (
        serial_client.get("/api/v1/health", headers={"Host": "127.0.0.1:8000"}).status_code == 200
    )
    with settings_client(tmp_path, allowed_hosts=["bogie.example.org"]) as named:
        assert named.get("/api/v1/health", headers={"Host": "bogie.example.org"}).status_code == 200


def test_tokens_are_long_read_from_a_file_and_refusals_throttled(
    guarded: TestClient, tmp_path: Path
) -> None:
    with pytest.raises(ValueError, match="at least 16 characters"):
        load_settings(token="s3cret")
    secret = tmp_path / "token"
    secret.write_text(TOKEN + "\n")
    assert load_settings(token_file=secret).token == TOKEN
    wrong = {"Authorization": "Bearer x"}
    for _ in range(10):
        assert guarded.post("/api/v1/jobs", json=SWEEP, headers=wrong).status_code == 403
    throttled = guarded.post("/api/v1/jobs", json=SWEEP, headers=wrong)
    assert throttled.status_code == 429 and int(throttled.headers["retry-after"]) >= 1


def test_output_size_is_bounded(serial_client: TestClient) -> None:
    # 1e8 re-orthonormalisations: some 12 GB of running estimates.
    body = {"kind": "lyapunov", "speed": 100, "count": 14, "duration": 1e4, "interval": 1e-4}
    response = serial_client.post("/api/v1/jobs", json=body)
    assert response.status_code == 422
    (error,) = response.json()["detail"]
    assert error["loc"] == ["body", "interval"] and "BOGIE_MAX_SAMPLES" in error["msg"]


def test_streams_and_submissions_are_limited(tmp_path: Path) -> None:
    with settings_client(
        tmp_path, submissions_per_minute=3, max_streams=3, max_streams_per_job=2
    ) as c:
        jobs = [c.post("/api/v1/jobs", json=SWEEP).json() for _ in range(3)]
        refused = c.post("/api/v1/jobs", json=SWEEP)
        assert refused.status_code == 429 and int(refused.headers["retry-after"]) >= 1
        slots = c.app.state.streams  # type: ignore[attr-defined]
        held = [slots.take(jobs[0]["id"]), slots.take(jobs[0]["id"])]  # the job's two streams
        events = f"/api/v1/jobs/{jobs[0]['id']}/events"
        busy = c.get(events)
        assert busy.status_code == 503 and busy.headers["retry-after"] == "5"
        held.append(slots.take(jobs[1]["id"]))  # and now three in all
        assert c.get(f"/api/v1/jobs/{jobs[2]['id']}/events").status_code == 503
        for give_back in held:
            give_back()
            give_back()  # (once is enough: the second does nothing)
        assert read_events(c, jobs[0]["id"])[-1]["event"] == "end"
        deadline = time.monotonic() + 5  # the stream's slot goes back when it has ended
        while slots._open and time.monotonic() < deadline:
            time.sleep(0.01)
        assert not slots._open


def test_cpu_time_is_estimated_and_a_deadline_enforced(tmp_path: Path) -> None:
    """The reported request: a sweep at 0.001-0.021 m/s in steps of 1e-6 m/s (about 118
    CPU-hours there). Below the speed floor now; at the floor, a long low-speed sweep is
    refused by its estimated CPU time, named; and a job past its deadline fails with the
    reason, its records kept."""
    from bogie.studies.cost import cpu_seconds_per_second

    assert cpu_seconds_per_second(1.0) > 5 * cpu_seconds_per_second(50.0)  # stiff when slow
    with settings_client(tmp_path, max_cpu_seconds=30.0, job_deadline_s=1.0) as c:
        slow = {
            "kind": "sweep",
            "v_start": 1.0,
            "v_end": 20.0,
            "dv": 0.01,
            "transient": 20.0,
            "record": 40.0,
        }
        response = c.post("/api/v1/jobs", json=slow)
        assert response.status_code == 422
        (error,) = response.json()["detail"]
        assert error["loc"] == ["body", "record"] and "s of CPU" in error["msg"]
        assert "BOGIE_MAX_CPU_SECONDS" in error["msg"]
        # Continuation and calibration count too: 2000 points of cycles, 250 evaluations to D.
        assert c.post("/api/v1/jobs", json={"kind": "continuation"}).status_code == 201
        slow_cycles = {"kind": "continuation", "max_points": 2000}
        many = {
            "kind": "calibration",
            "unknowns": [{"name": "kpy", "low": 1e6, "high": 1e7}],
            "targets": [{"quantity": "branch_point_speed", "value": 125.0}],
        }
        for body, field in ((slow_cycles, "max_points"), (many, "max_evaluations")):
            response = c.post("/api/v1/jobs", json=body)
            assert response.status_code == 422, response.text
            (error,) = response.json()["detail"]
            assert error["loc"] == ["body", field] and "s of CPU" in error["msg"]
        # Within the estimate, past the deadline: hunting speeds for a while.
        long = {"kind": "sweep", "v_start": 100.0, "v_end": 110.0, "dv": 0.1, "record": 60.0}
        job = c.post("/api/v1/jobs", json=long).json()
        end = read_events(c, job["id"])
        assert end[-1]["data"]["status"] == "failed"
        assert "deadline of 1 s" in end[-1]["data"]["error"]
        kept = c.get(f"/api/v1/jobs/{job['id']}").json()
        assert kept["status"] == "failed" and kept["records"] == len(end) - 1


def test_a_result_is_written_by_record_in_parts_and_a_finished_one_kept(
    tmp_path: Path,
) -> None:
    """A finished sweep's /result is written record by record in parts of 64 KiB, byte for
    byte the document assembled from its records; later requests get the kept body, with
    its length (the records are not read again: removed behind the server's back, it still
    comes), unless nothing is kept (BOGIE_RESULT_CACHE_BYTES=0): then a result whose records
    went while it was written ends unfinished, never as a document that claims to be whole."""
    import sqlite3

    from app.jobs.results import PART_BYTES, ResultChanged, render
    from app.main import create_app
    from bogie.dynamics.executors import SerialExecutor
    from tests.app.conftest import BASE_URL

    sweep = {**SWEEP, "v_end": 102.0, "dv": 0.2}  # 61 speeds: some 190 KB of JSON
    for cache, database in ((64 << 20, tmp_path / "a.sqlite"), (0, tmp_path / "b.sqlite")):
        settings = load_settings(database=database, workers=1, result_cache_bytes=cache)
        app = create_app(settings, executor=SerialExecutor())  # its store: the SQLite file
        with TestClient(app, base_url=BASE_URL) as c:
            job = c.post("/api/v1/jobs", json=sweep).json()
            assert read_events(c, job["id"])[-1]["data"]["status"] == "succeeded"
            url = f"/api/v1/jobs/{job['id']}/result"
            with c.stream("GET", url) as response:
                chunks = list(response.iter_raw())
            body = b"".join(chunks)
            assert "content-length" not in response.headers and len(body) > 2 * PART_BYTES
            assert [len(chunk) for chunk in chunks[:-1]] == [PART_BYTES] * (len(chunks) - 1)
            stored = c.app.state.jobs  # type: ignore[attr-defined]
            records = [r for _, r in stored.records_after(job["id"], 0)]
            assert body == render(stored.get(job["id"]), records, "json")
            with sqlite3.connect(database) as db:
                db.execute("DELETE FROM records WHERE job_id = ?", (job["id"],))
            if cache:
                again = c.get(url)
                assert again.content == body and again.headers["content-length"] == str(len(body))
            else:
                with pytest.raises(ResultChanged):
                    c.get(url)
            csv = c.get(url, params={"format": "csv"})
            assert csv.headers["content-type"].startswith("text/csv")


def test_a_task_past_its_cpu_budget_is_stopped_in_the_worker(
    tmp_path: Path, worker_pool: Any
) -> None:
    """The budget of every task of a job: BOGIE_CPU_BUDGET_FACTOR times the job's estimated
    CPU time, at least BOGIE_CPU_BUDGET_FLOOR_S; the worker pool's workers enforce it (the
    kernel's RLIMIT_CPU). Here a factor that leaves the floor, 5 s, to a sweep of some 30 s
    (two tasks, a direction each); a small sweep after it (its fresh worker loads the kernels
    in its budget) succeeds."""
    from app.jobs.store import InMemoryJobStore
    from app.main import create_app
    from bogie.dynamics.executors import Task
    from bogie.studies.kernels import compile_kernels
    from tests.app.conftest import BASE_URL

    # The kernels on disk first (a fresh worker loads them in a second, compiles in 25).
    list(worker_pool.stream([Task(compile_kernels, ("integrator",))]))
    settings = load_settings(
        database=tmp_path / "x.sqlite", workers=2, cpu_budget_factor=1e-9, cpu_budget_floor_s=5.0
    )
    app = create_app(settings, store=InMemoryJobStore(), executor=worker_pool)
    with TestClient(app, base_url=BASE_URL) as c:
        long = {"kind": "sweep", "v_start": 100.0, "v_end": 110.0, "dv": 0.1, "record": 60.0}
        job = c.post("/api/v1/jobs", json=long).json()
        end = read_events(c, job["id"])[-1]["data"]
        assert end["status"] == "failed", end
        assert "CPU budget of 5 s" in end["error"] and "BOGIE_CPU_BUDGET_FACTOR" in end["error"]
        small = c.post("/api/v1/jobs", json=SWEEP).json()  # the pool goes on
        done = read_events(c, small["id"])[-1]["data"]
        assert done["status"] == "succeeded", done


UNKNOWN_KEYS = {f"k{n:06d}": 1 for n in range(60_000)}  # some 840 kB of JSON


def test_a_body_of_many_bad_keys_gets_a_short_answer(guarded: TestClient) -> None:
    """A 422 lists at most MAX_ERRORS fields and never repeats the input (a missing field's
    input is the whole body): tens of thousands of unknown keys are answered in a few lines."""
    from app.api.errors import MAX_ERRORS

    bodies = (
        ("/api/v1/presets/check", {"values": UNKNOWN_KEYS}),
        ("/api/v1/presets", {"name": "many", "values": UNKNOWN_KEYS}),
        ("/api/v1/jobs", {"kind": "sweep", **UNKNOWN_KEYS}),
        ("/api/v1/jobs", {**SWEEP, "params": {"overrides": UNKNOWN_KEYS}}),
        ("/api/v1/jobs", {**SWEEP, "params": {"values": UNKNOWN_KEYS}}),
    )
    for path, body in bodies:
        response = guarded.post(path, json=body, headers=GOOD)
        assert response.status_code == 422, (path, response.text[:200])
        assert len(response.content) < 20_000, (path, len(response.content))
        errors = response.json()["detail"]
        assert 1 <= len(errors) <= MAX_ERRORS + 1
        assert all(set(error) == {"loc", "msg", "type"} for error in errors), errors[0]
        assert all(len(error["msg"]) < 1_000 for error in errors), (path, errors[0]["msg"][:200])
    # A bogie's parameters: the count of unknown names and a few of them, found before each
    # becomes an error of its own.
    for params, said in (
        ({"values": UNKNOWN_KEYS}, "60000 unknown parameters, e.g. k000000"),
        ({"overrides": UNKNOWN_KEYS}, "'k000004', 'and 59995 more'"),
    ):
        detail = guarded.post("/api/v1/jobs", json={**SWEEP, "params": params}, headers=GOOD)
        assert said in detail.json()["detail"][0]["msg"], detail.text[:300]
    # The extra keys of a job: the first MAX_ERRORS, then how many more.
    *listed, more = guarded.post(
        "/api/v1/jobs", json={**SWEEP, **UNKNOWN_KEYS}, headers=GOOD
    ).json()["detail"]
    assert len(listed) == MAX_ERRORS and more["type"] == "too_many_errors"
    assert f"and {60_000 - MAX_ERRORS} more errors" in more["msg"]


def test_requests_without_the_token_are_limited_on_every_route(tmp_path: Path) -> None:
    """The open routes (health, presets, studies, the page) and the refusals for want of the
    token count toward BOGIE_ANONYMOUS_REQUESTS_PER_MINUTE per client; the token's do not."""
    with settings_client(tmp_path, token=TOKEN, anonymous_requests_per_minute=5) as c:
        paths = ("/api/v1/health", "/api/v1/studies", "/", "/api/v1/jobs", "/openapi.json")
        assert [c.get(path).status_code for path in paths] == [200, 200, 200, 401, 200]
        for path in (*paths, "/api/v1/presets", "/ui/dashboard.js"):
            refused = c.get(path)
            assert refused.status_code == 429, path
            assert int(refused.headers["retry-after"]) >= 1 and refused.json()["detail"]
        check = c.post("/api/v1/presets/check", json={"values": UNKNOWN_KEYS})
        assert check.status_code == 429
    # Their bodies are small (a parameter set at most): a larger one is not even read.
    with settings_client(tmp_path, token=TOKEN) as c:
        large = c.post("/api/v1/presets/check", json={"values": UNKNOWN_KEYS})
        assert large.status_code == 413 and "bytes" in large.json()["detail"]
        assert (
            c.post("/api/v1/presets/check", json={"values": UNKNOWN_KEYS}, headers=GOOD).status_code
            == 422
        )  # (read, with the token)
        # With the token: served, and not counted.
        for _ in range(10):
            assert c.get("/api/v1/health", headers=GOOD).status_code == 200
        assert c.get("/api/v1/jobs", headers=GOOD).status_code == 200


def open_slowly(server: LiveServer, count: int) -> list[socket.socket]:
    """``count`` connections that have sent a request line and one header, and no more."""
    connections = []
    for _ in range(count):
        connection = socket.create_connection(("127.0.0.1", server.port), timeout=30)
        connection.sendall(b"GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: 1\r\n")
        connections.append(connection)
    return connections


def answer_of(connection: socket.socket) -> bytes:
    """What the server sent on ``connection`` until it closed it (within its timeout)."""
    received = b""
    while chunk := connection.recv(4096):
        received += chunk
    return received


def test_clients_slow_to_send_their_headers_are_cut_off_and_take_no_capacity(
    tmp_path: Path,
) -> None:
    """Three times BOGIE_MAX_CONNECTIONS connections that never finish their headers: the
    other clients are served meanwhile and after, and each slow one gets 408 and is closed."""
    server = LiveServer(
        tmp_path / "jobs.sqlite", workers=1, BOGIE_MAX_CONNECTIONS="10", BOGIE_HEADER_TIMEOUT_S="2"
    ).start()
    slow: list[socket.socket] = []
    try:
        slow = open_slowly(server, 30)
        with server.client() as http:
            assert [http.get("/api/v1/health").status_code for _ in range(5)] == [200] * 5
        answers = [answer_of(connection) for connection in slow]
        # (Closed on the server's side, drained for a while: they take no capacity either.)
        with server.client() as http:
            assert http.get("/api/v1/health").status_code == 200
    finally:
        for connection in slow:
            connection.close()
        server.stop()
    assert all(answer.startswith(b"HTTP/1.1 408 ") for answer in answers), answers[0]
    assert b'"detail"' in answers[0]


def test_headers_beyond_their_limit_are_refused_unread(tmp_path: Path) -> None:
    from app.api.connections import MAX_HEADER_BYTES

    server = LiveServer(tmp_path / "jobs.sqlite", workers=1).start()
    answers = []
    try:
        for size in (MAX_HEADER_BYTES // 2, 2_000_000):
            with socket.create_connection(("127.0.0.1", server.port), timeout=30) as connection:
                request = b"GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close"
                try:
                    connection.sendall(request + b"\r\nX-Large: " + b"a" * size + b"\r\n\r\n")
                except ConnectionError:  # (closed before it had all: the answer is waiting)
                    pass
                answers.append(answer_of(connection))
    finally:
        server.stop()
    assert answers[0].startswith(b"HTTP/1.1 200 ")
    assert answers[1].startswith(b"HTTP/1.1 431 ") and b'"detail"' in answers[1]


def test_a_server_at_its_limit_says_when_to_retry(tmp_path: Path) -> None:
    """Event streams of a running job take the server's capacity (BOGIE_MAX_CONNECTIONS: the
    streams and the client's kept-alive connection): the request past it is 503, in the
    service's error body, with Retry-After."""
    server = LiveServer(tmp_path / "jobs.sqlite", workers=1, BOGIE_MAX_CONNECTIONS="10").start()
    long = {"kind": "sweep", "v_start": 80.0, "v_end": 120.0, "dv": 0.05, "record": 5.0}
    streams: list[socket.socket] = []
    try:
        with server.client() as http:
            job = http.post("/api/v1/jobs", json=long).json()
            for _ in range(11):
                stream = socket.create_connection(("127.0.0.1", server.port), timeout=30)
                streams.append(stream)
                stream.sendall(
                    f"GET /api/v1/jobs/{job['id']}/events HTTP/1.1\r\n"
                    "Host: 127.0.0.1\r\n\r\n".encode()
                )
                head = stream.recv(4096)
                if not head.startswith(b"HTTP/1.1 200 "):
                    head += answer_of(stream)  # (the server closes it)
                    break
            http.post(f"/api/v1/jobs/{job['id']}/cancel")
    finally:
        for stream in streams:
            stream.close()
        server.stop()
    assert len(streams) <= 10  # (with the client's kept-alive connection: at the limit)
    status, _, rest = head.partition(b"\r\n")
    assert status == b"HTTP/1.1 503 Service Unavailable"
    headers, _, body = rest.partition(b"\r\n\r\n")
    assert b"\r\nretry-after: 5" in b"\r\n" + headers
    assert json.loads(body)["detail"]


def test_an_unhealthy_store_says_when_to_retry(tmp_path: Path) -> None:
    from app.main import create_app
    from bogie.dynamics.executors import SerialExecutor
    from tests.app.conftest import BASE_URL
    from tests.app.test_failures import ReadOnlyStore

    settings = load_settings(database=tmp_path / "jobs.sqlite", workers=1)
    store = ReadOnlyStore(settings.database)
    with TestClient(
        create_app(settings, store=store, executor=SerialExecutor()), base_url=BASE_URL
    ) as c:
        store.read_only = True
        answer = c.get("/api/v1/health")
    assert answer.status_code == 503 and int(answer.headers["retry-after"]) >= 1


def test_a_lone_surrogate_in_a_body_is_a_422_never_a_server_error(
    serial_client: TestClient,
) -> None:
    # JSON may escape half of a surrogate pair (\udfff), which is no Unicode text; pydantic
    # raises UnicodeEncodeError where a field parses such text (a number given as a string).
    bodies = (
        '{"kind": "calibration", "targets": [{"quantity": "hopf_speed", "value": "\\udfff"}]}',
        '{"kind": "sweep", "v_start": "\\udfff", "v_end": 100, "dv": 1}',
        '{"kind": "sweep", "v_start": 90, "v_end": 100, "dv": 1, "keep": ["\\ud800"]}',
    )
    for body in bodies:
        response = serial_client.post(
            "/api/v1/jobs", content=body, headers={"content-type": "application/json"}
        )
        assert response.status_code == 422, (body, response.text)
        assert response.json()["detail"][0]["loc"][0] == "body"


def test_the_limits_and_the_budget_read_the_cost_on_the_executor_s_workers(
    tmp_path: Path,
) -> None:
    """A sweep's cost depends on its workers (each chunk after the first warms up): the limit
    at submission and the tasks' CPU budget both read it on the executor's workers, not on
    BOGIE_WORKERS (which a Dask cluster, or an executor given to the app, does not have)."""
    from app.jobs.service import cpu_budget
    from app.jobs.store import InMemoryJobStore
    from app.main import create_app
    from bogie.dynamics.executors import SerialExecutor
    from tests.app.conftest import BASE_URL

    sweep = {**SWEEP, "v_start": 60.0, "v_end": 100.0, "transient": 5.0, "record": 5.0}
    study = registry.get("sweep")
    options = study.parse({k: v for k, v in sweep.items() if k != "kind"})
    one, four = (study.cost(options, workers).cpu_seconds for workers in (1, 4))
    assert four > 1.05 * one
    settings = load_settings(workers=4, max_cpu_seconds=(one + four) / 2)
    app = create_app(settings, store=InMemoryJobStore(), executor=SerialExecutor())
    with TestClient(app, base_url=BASE_URL) as c:
        submitted = c.post("/api/v1/jobs", json={**sweep, "v_end": 60.0})  # a quick one
        assert submitted.status_code == 201, submitted.text
        jobs = c.app.state.jobs  # type: ignore[attr-defined]
        assert jobs.cost("sweep", options).cpu_seconds == one
        budget = jobs.cpu_budget(jobs.get(submitted.json()["id"]))
        quick = study.cost(
            study.parse({**{k: v for k, v in sweep.items() if k != "kind"}, "v_end": 60.0}), 1
        )
        assert budget == cpu_budget(quick.cpu_seconds, settings)
        accepted = c.post("/api/v1/jobs", json=sweep)  # within the limit on one worker
        assert accepted.status_code == 201, accepted.text
        c.delete(f"/api/v1/jobs/{accepted.json()['id']}")
