"""The Python client against a real server (``bogie-lab serve`` in its own process): a sweep
submitted, streamed through a proxy that drops the connection in the middle of the records
(the client reconnects with Last-Event-ID), compared with the service's result and with the
same request run in the core; every study's result, as the core's function gives it; a
token-protected server; a bad request's 422; a cancel. (The example notebook, which uses the
client: tests/test_notebooks.py.)"""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx2
import numpy as np
import pytest

from bogie import SimulationResult, presets, simulate, state
from bogie.client import Client, Job, ServiceError, describe, server_sent_events
from bogie.studies import registry
from bogie.studies.analyze import Analysis, analyze
from bogie.studies.calibrate import calibrate
from bogie.studies.lyapunov import lyapunov_exponents
from bogie.studies.simulate import simulation
from bogie.studies.sweep import SweepResult, sweep
from tests.app.live import LiveServer
from tests.test_studies import REQUESTS  # a cheap request of every study

TOKEN = "a-client-token-of-sixteen-or-more-characters"
# Both directions on the server's 2 workers: one chunk a direction, as in the core's serial
# run, so the records are the same to the bit (only the two directions interleave).
SWEEP = {
    "kind": "sweep",
    "params": {"preset": "reference"},
    "v_start": 82.0,
    "v_end": 92.0,
    "dv": 1.0,
    "direction": "both",
    "transient": 1.0,
    "record": 4.0,
}


class DroppingProxy:
    """A TCP proxy to ``port`` that cuts its first ``drops`` connections after ``limit`` bytes
    from the server (in the middle of an event, as a network would), both ways at once."""

    def __init__(self, port: int, limit: int, drops: int) -> None:
        self.upstream, self.limit, self.drops = port, limit, drops
        self.connections = self.dropped = 0
        self.drop_times: list[float] = []
        self._listener = socket.create_server(("127.0.0.1", 0))
        self.url = f"http://127.0.0.1:{self._listener.getsockname()[1]}"
        self._lock = threading.Lock()
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                downstream, _ = self._listener.accept()
            except OSError:
                return  # closed
            try:
                upstream = socket.create_connection(("127.0.0.1", self.upstream))
            except OSError:
                downstream.close()  # the server is down: as a refused connection
                continue
            with self._lock:
                self.connections += 1
                cut = self.connections <= self.drops
            pair = (downstream, upstream)
            threading.Thread(
                target=self._pump, args=(downstream, upstream, None, pair), daemon=True
            ).start()
            threading.Thread(
                target=self._pump,
                args=(upstream, downstream, self.limit if cut else None, pair),
                daemon=True,
            ).start()

    def _pump(
        self,
        source: socket.socket,
        target: socket.socket,
        limit: int | None,
        pair: tuple[socket.socket, socket.socket],
    ) -> None:
        sent = 0
        try:
            while data := source.recv(65536):
                if limit is not None and sent + len(data) >= limit:
                    target.sendall(data[: limit - sent])
                    with self._lock:
                        self.dropped += 1
                        self.drop_times.append(time.time())
                    break
                target.sendall(data)
                sent += len(data)
        except OSError:
            pass
        for end in pair:  # the other pump's recv returns too
            try:
                end.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            end.close()

    def close(self) -> None:
        self._listener.close()


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    # With the study of tests.toy_study (a study from outside the package) besides the built-in.
    database = tmp_path_factory.mktemp("client") / "jobs.sqlite"
    live = LiveServer(database, BOGIE_STUDIES="tests.toy_study").start()
    yield live
    live.stop()


@pytest.fixture
def client(server: LiveServer) -> Iterator[Client]:
    with Client(server.url) as client:
        yield client


def stream_bytes(url: str, job_id: str) -> int:
    """The size of the whole event stream of a finished job (headers included, roughly)."""
    with httpx2.stream("GET", f"{url}/api/v1/jobs/{job_id}/events", timeout=60) as response:
        return sum(len(chunk) for chunk in response.iter_raw()) + 300


def by_path(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return sorted(records, key=lambda r: (r["direction"], r["index"]))


def test_a_stream_dropped_in_the_middle_yields_every_record_once_as_the_api_and_the_core(
    server: LiveServer, client: Client
) -> None:
    job = client.submit(SWEEP)
    assert isinstance(job, Job) and job.kind == "sweep"
    first = list(client.stream(job))  # while it runs
    finished = client.wait(job, timeout=120)
    assert finished.status == "succeeded", finished.error
    assert len(first) == finished.info["records"] == 22

    # Again through a proxy that cuts three connections, each a quarter of the way through
    # what it carries (after the headers and some records, inside an event).
    limit = stream_bytes(server.url, job.id) // 4
    proxy = DroppingProxy(server.port, limit=limit, drops=3)
    try:
        with Client(proxy.url) as through:
            again = list(through.stream(job.id))
    finally:
        proxy.close()
    assert proxy.dropped == 3 and proxy.connections == 4
    assert again == first

    document = client.document(job)
    assert document["job"] == {
        "id": job.id,
        "kind": "sweep",
        "status": "succeeded",
        "complete": True,
        "records": 22,
    }
    assert first == document["records"]  # the service's result: the same records, same order

    # The same request in the core, in this process.
    study = registry.get("sweep")
    options = study.parse({k: v for k, v in finished.info["spec"].items() if k != "kind"})
    core = list(study.run(options))
    assert by_path(first) == by_path(core)  # exactly: JSON keeps every float's bits

    result = client.result(job)
    assert isinstance(result, SweepResult)
    expected = study.document(options, core)
    assert by_path(result.to_dict()["records"]) == by_path(expected["records"])
    assert result.ranges("up") == SweepResult.from_dict(expected).ranges("up")
    assert result.ranges("down") == SweepResult.from_dict(expected).ranges("down")


def test_a_simulation_comes_back_as_the_cores_simulation_result(client: Client) -> None:
    job = client.submit("simulate", speed=100.0, t_end=1.0, sample_rate=50.0)
    assert client.wait(job, timeout=120).status == "succeeded"
    result = client.result(job)
    assert isinstance(result, SimulationResult)
    core = simulate(presets.get(presets.DEFAULT), 100.0, state(yw1=0.012), 1.0, sample_rate=50.0)
    assert result.to_dict() == core.to_dict()
    assert np.array_equal(result.y, core.y) and result.last_step == core.last_step


def _sweep(o: Any) -> SweepResult:
    result = SweepResult(o.params.build(), tuple(o.keep))
    for record in sweep(o.params.build(), o):
        result.add(record)
    return result


def _document(name: str) -> Callable[[Any], Any]:
    return lambda o: registry.get(name).compute(o)


# Each study's request (tests/test_studies.py's) computed by the core's Python function, as a
# user of the core calls it: the result the client must give back, of the same type.
CORE: dict[str, Callable[[Any], Any]] = {
    "simulate": lambda o: simulation(o.params.build(), o),
    "sweep": _sweep,
    "analysis": lambda o: analyze(o.params.build(), o),
    "lyapunov": lambda o: lyapunov_exponents(o.params.build(), o),
    # No result object holds these: their documents, as study.compute returns them.
    "stationary": _document("stationary"),
    "continuation": _document("continuation"),
    "calibration": lambda o: list(calibrate(o))[-1],
    "map": _document("map"),  # (its points are critical_speed_map's: tests/bogie/test_map.py)
    "attractors": _document("attractors"),  # (its records attractor_map's: test_attractors.py)
    "basin": _document("basin"),  # (its records basin_records': tests/bogie/test_basin.py)
    "damping": _document("damping"),  # a study of tests.toy_study, which declares no reader
}


def comparable(result: Any) -> Any:
    """What two results equal in: a result object's document (a sweep's records in path
    order, and without the options the service's document adds as its settings), else the
    object."""
    if isinstance(result, SweepResult):
        data = result.to_dict()
        return {**data, "records": by_path(data["records"]), "settings": None}
    if isinstance(result, SimulationResult | Analysis):
        return json.loads(json.dumps(result.to_dict()))
    return json.loads(json.dumps(result)) if isinstance(result, dict) else result


def test_every_study_is_computed_here_by_the_core() -> None:
    assert set(CORE) == set(registry.studies()) == set(REQUESTS)


@pytest.mark.parametrize("name", list(REQUESTS))
def test_every_study_comes_back_from_the_client_as_the_core_computes_it(
    client: Client, name: str
) -> None:
    job = client.submit(name, **REQUESTS[name])
    finished = client.wait(job, timeout=300)
    assert finished.status == "succeeded", finished.error
    study = registry.get(name)
    options = study.parse({k: v for k, v in finished.info["spec"].items() if k != "kind"})
    result, core = client.result(job), CORE[name](options)
    assert type(result) is type(core)
    assert comparable(result) == comparable(core)
    assert client.document(job)["job"]["complete"] is True


def test_a_stream_dropped_while_the_job_runs_resumes(server: LiveServer, client: Client) -> None:
    job = client.submit({**SWEEP, "v_start": 80.0, "v_end": 100.0, "record": 10.0})
    proxy = DroppingProxy(server.port, limit=6000, drops=2)  # after a record or two
    try:
        with Client(proxy.url) as through:
            records = list(through.stream(job))
    finally:
        proxy.close()
    finished = client.wait(job, timeout=120)
    assert finished.status == "succeeded", finished.error
    assert proxy.dropped == 2 and proxy.connections == 3
    assert proxy.drop_times[0] < finished.info["finished"]  # the first while it ran
    assert [r["index"] for r in records if r["direction"] == "up"] == list(range(21))
    assert [r["index"] for r in records if r["direction"] == "down"] == list(range(21))
    assert records == client.document(job)["records"]


@pytest.mark.slow
def test_a_stream_outlives_a_killed_server_and_its_restart(tmp_path: Path) -> None:
    database = tmp_path / "jobs.sqlite"
    first = LiveServer(database).start()
    second = LiveServer(database)  # on the same port, started while the client reconnects
    second.port, second.url = first.port, first.url
    body = {**SWEEP, "v_start": 60.0, "v_end": 100.0, "dv": 0.25, "record": 10.0}
    restart = threading.Thread(target=second.start)
    try:
        with Client(first.url, retries=100) as client:  # patience for a slow start
            job = client.submit(body)
            records = []
            for record in client.stream(job):
                records.append(record)
                if len(records) == 20:
                    assert client.job(job).status == "running"
                    first.kill()  # mid-sweep: no end event, the connection reset
                    restart.start()
            restart.join()
            finished = client.wait(job, timeout=120)
            stored = client.document(job)["records"]
    finally:
        first.stop()
        if restart.ident is not None:
            restart.join()
        second.stop()
    assert finished.status == "succeeded", finished.error
    assert records == stored  # each once, in the order stored
    for direction in ("up", "down"):
        indices = [r["index"] for r in records if r["direction"] == direction]
        assert indices == list(range(161)), direction


def test_a_token_protected_server_works_through_the_client(tmp_path: Path) -> None:
    live = LiveServer(tmp_path / "jobs.sqlite", BOGIE_TOKEN=TOKEN).start()
    try:
        with Client(live.url) as anonymous:
            with pytest.raises(ServiceError) as refused:
                anonymous.submit(SWEEP)
            assert refused.value.status == 401 and "bearer token" in refused.value.detail
        with Client(live.url, token="not-the-token-but-long-enough") as wrong:
            with pytest.raises(ServiceError) as refused:
                wrong.jobs()
            assert refused.value.status == 403
        with Client(live.url, token=TOKEN) as client:
            job = client.submit("sweep", **{k: v for k, v in SWEEP.items() if k != "kind"})
            with Client(live.url) as anonymous:  # closed reads: the stream needs it too
                with pytest.raises(ServiceError) as refused:
                    next(iter(anonymous.stream(job)))
                assert refused.value.status == 401
            records = list(client.stream(job))
            assert client.wait(job, timeout=120).status == "succeeded"
            assert [j.id for j in client.jobs()] == [job.id]
            assert client.job(job.id).info["records"] == len(records) == 22
            assert records == client.document(job)["records"]
            assert isinstance(client.result(job), SweepResult)
    finally:
        live.stop()


def test_a_bad_request_raises_the_services_422_detail(client: Client) -> None:
    with pytest.raises(ServiceError) as bad:
        client.submit("sweep", v_start=90.0, v_end=80.0, dv=1.0)
    error = bad.value
    assert error.status == 422
    assert [e["loc"][-1] for e in error.detail] == ["dv"]
    assert "dv must have the sign of v_end - v_start" in str(error)
    assert "422: sweep.dv: " in str(error) and str(error).startswith("POST ")
    with pytest.raises(ServiceError) as unknown_kind:
        client.submit("no-such-study", speed=100.0)
    assert unknown_kind.value.status == 422
    # (The server's studies: this process may have registered a test's study besides them.)
    served = httpx2.get(f"{client.url}/api/v1/studies", timeout=10).json()["studies"]
    assert all(study["name"] in str(unknown_kind.value) for study in served)
    with pytest.raises(ServiceError) as unknown:
        client.job("0" * 32)
    assert unknown.value.status == 404


def test_cancel_stops_a_running_job_and_keeps_a_finished_one(client: Client) -> None:
    job = client.submit({**SWEEP, "v_start": 60.0, "v_end": 130.0, "dv": 0.1, "record": 20.0})
    stream = client.stream(job)
    next(stream)  # it runs
    stream.close()
    cancelled = client.cancel(job)
    assert cancelled.status == "cancelled"
    records = list(client.stream(job))  # to the end event
    assert 1 <= len(records) < 2 * 701
    done = client.wait(job, timeout=30)
    assert done.status == "cancelled" and done.info["records"] == len(records)
    time.sleep(0.5)
    assert client.job(job).info["records"] == len(records)  # nothing more is computed
    assert client.cancel(job).status == "cancelled"  # a finished job: kept, not deleted
    assert client.job(job).status == "cancelled"


def test_a_delete_acts_only_on_the_job_as_the_caller_saw_it(client: Client) -> None:
    job = client.submit(SWEEP)
    seen = client.job(job)  # queued or running
    client.wait(job, timeout=60)
    with pytest.raises(ServiceError) as moved_on:
        client.delete(seen)  # it finished since: nothing is done
    assert moved_on.value.status == 409
    assert client.job(job).status == "succeeded" and client.document(job)["records"]
    client.delete(job.id)  # given an id: in the status it has now
    with pytest.raises(ServiceError) as gone:
        client.job(job)
    assert gone.value.status == 404


def test_events_are_read_as_the_sse_format_says() -> None:
    lines = [
        "id: 1",
        "event: record",
        'data: {"a":',
        "data: 1}",
        "",
        ": keepalive",
        "",
        "event:end",
        "data:{}",
        "",
        "id: 2",
    ]  # (an event cut off: not yielded)
    assert list(server_sent_events(iter(lines))) == [
        {"id": "1", "event": "record", "data": '{"a":\n1}'},
        {"event": "end", "data": "{}"},
    ]
    assert describe(
        [
            {"loc": ["body", "sweep", "dv"], "msg": "bad"},
            {"loc": ["query", "limit"], "msg": "too big"},
        ]
    ) == ("sweep.dv: bad; query.limit: too big")
