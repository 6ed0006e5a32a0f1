"""A Python client of the bogie-lab service (``bogie-lab serve``), for notebooks and scripts.

    >>> from bogie.client import Client
    >>> client = Client("http://127.0.0.1:8000")          # token=...: the service's BOGIE_TOKEN
    >>> job = client.submit("sweep", v_start=80, v_end=90, dv=1, direction="both")
    >>> for record in client.stream(job):                 # one record per speed, as computed
    ...     print(record["speed"], record["classification"]["label"])
    >>> result = client.result(job)                       # a SweepResult, as the core's sweep

The records are the JSON records the study's ``run`` yields in the core (the service stores
and streams them); :meth:`Client.result` reads the job's document back into the core's result
object through the study registry (the reader each study declares for its document's
format, ``Study.from_document``). An error answer of the service raises
:class:`ServiceError` with its status and ``detail``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import quote

import httpx2

from bogie.errors import BogieError
from bogie.studies import registry


class ServiceError(BogieError):
    """The service answered with an error: ``status`` (HTTP) and the service's ``detail`` (a
    message, or for 422 the list of errors, each with the field's ``loc`` and a ``msg``)."""

    def __init__(self, status: int, detail: Any, method: str = "", url: str = "") -> None:
        self.status, self.detail = status, detail
        super().__init__(f"{method} {url}: {status}: {describe(detail)}".strip())


class ServiceUnreachable(BogieError):
    """No answer came from the service (the connection refused or timed out, no such host)."""


def describe(detail: Any) -> str:
    """A service error's ``detail`` as one line: a 422's errors as ``field: message; ...``
    (the field's ``loc`` without its leading ``body``)."""
    if not isinstance(detail, list):
        return str(detail)

    def one(error: Any) -> str:
        if not isinstance(error, dict):
            return str(error)
        loc = list(error.get("loc", ()))
        where = loc[1:] if loc[:1] == ["body"] and len(loc) > 1 else loc
        return f"{'.'.join(str(part) for part in where)}: {error.get('msg', '')}"

    return "; ".join(one(error) for error in detail)


@dataclass(frozen=True)
class Job:
    """A job as the service last described it (``GET /api/v1/jobs/{id}``): ``info`` holds
    the whole description (spec, progress, records, timings, error)."""

    id: str
    kind: str
    status: str
    info: dict[str, Any] = field(compare=False, repr=False)

    @classmethod
    def of(cls, info: dict[str, Any]) -> Job:
        return cls(id=info["id"], kind=info["kind"], status=info["status"], info=info)

    @property
    def finished(self) -> bool:
        """Succeeded, failed or cancelled: the service gives a finished job its end time."""
        return self.info.get("finished") is not None

    @property
    def error(self) -> str | None:
        return self.info.get("error")


JobRef = Job | str


def _id(job: JobRef) -> str:
    return job.id if isinstance(job, Job) else job


class Client:
    """The jobs API of the service at ``url``, with ``token`` (its ``BOGIE_TOKEN``) sent as a
    bearer token where one is set, on the event streams too (the service takes it there: its
    tickets are for a browser's EventSource, which sends no header). ``timeout`` [s] bounds
    each request; a stream waits up to ``stream_timeout`` [s] for a byte (the service sends a
    keepalive every 15 s) and reconnects up to ``retries`` times in a row without a record,
    waiting 0.1 s, 0.2 s, ... up to 2 s between (10: about 13 s, a restart of the service)."""

    def __init__(
        self,
        url: str,
        token: str | None = None,
        *,
        timeout: float = 30.0,
        stream_timeout: float = 60.0,
        retries: int = 10,
    ) -> None:
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self.url = url.rstrip("/")
        self.retries, self.stream_timeout = retries, stream_timeout
        self._http = httpx2.Client(base_url=f"{self.url}/api/v1", headers=headers, timeout=timeout)

    def close(self) -> None:
        self._http.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def _request(self, method: str, path: str, **options: Any) -> httpx2.Response:
        response = self._http.request(method, path, **options)
        _raise_for_status(response)
        return response

    def preset(self, name: str) -> dict[str, Any]:
        """A preset as the service describes it (``GET /api/v1/presets/NAME``), a shipped one
        or a user's: its ``name``, ``description``, ``user`` (whether a user preset) and
        ``values`` (every parameter), with the parameters' units and meanings. ServiceError
        for an error answer (404: no such preset, 401: a service whose reads need the
        token), ServiceUnreachable where none came."""
        try:
            response = self._request("GET", f"/presets/{quote(name, safe='')}")
        except httpx2.TransportError as exc:
            raise ServiceUnreachable(f"no answer from the service at {self.url}: {exc}") from exc
        try:
            answer = response.json()
        except ValueError:
            answer = None
        if not (isinstance(answer, dict) and isinstance(answer.get("values"), dict)):
            detail = "the answer is no preset (is this a bogie-lab service?)"
            raise ServiceError(response.status_code, detail, "GET", str(response.request.url))
        return answer

    def submit(self, kind_or_spec: str | Mapping[str, Any], **fields: Any) -> Job:
        """Submit a job: a study's name (``"sweep"``, see ``GET /api/v1/studies``) and its
        options as keywords, or a whole job body (``{"kind": ..., ...}``) with keywords
        overriding it. ``params`` is ``{"preset": NAME, "overrides": {...}}``."""
        if isinstance(kind_or_spec, str):
            spec: dict[str, Any] = {"kind": kind_or_spec, **fields}
        else:
            spec = {**kind_or_spec, **fields}
        return Job.of(self._request("POST", "/jobs", json=spec).json())

    def jobs(
        self, status: str | None = None, kind: str | None = None, limit: int = 50, offset: int = 0
    ) -> list[Job]:
        """Jobs, newest first (one page of ``limit`` from ``offset``)."""
        query = {"status": status, "kind": kind, "limit": limit, "offset": offset}
        page = self._request(
            "GET", "/jobs", params={k: v for k, v in query.items() if v is not None}
        ).json()
        return [Job.of(info) for info in page["jobs"]]

    def job(self, job: JobRef) -> Job:
        """The job as it is now."""
        return Job.of(self._request("GET", f"/jobs/{_id(job)}").json())

    def wait(self, job: JobRef, timeout: float | None = None, poll: float = 0.2) -> Job:
        """The job once it has finished (succeeded, failed or cancelled), or is interrupted
        (a server stopped while it ran, one that waits for ``POST /jobs/ID/resume``: it may
        never go on by itself); TimeoutError after ``timeout`` [s]."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            current = self.job(job)
            if current.finished or current.status == "interrupted":
                return current
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError(f"job {current.id} is {current.status} after {timeout} s")
            time.sleep(poll)
            poll = min(2 * poll, 2.0)

    def cancel(self, job: JobRef) -> Job:
        """Cancel an unfinished job; a finished one is returned as it is (and kept)."""
        try:
            return Job.of(self._request("POST", f"/jobs/{_id(job)}/cancel").json())
        except ServiceError as exc:
            if exc.status != 409:  # 409: it has finished (and is kept)
                raise
            return self.job(job)

    def delete(self, job: JobRef) -> None:
        """Delete a finished job with its records (an unfinished one is cancelled instead),
        only in the status it has in ``job`` (given an id: its status read now): if the job
        has moved on since (it finished while the caller decided), nothing is done and a
        ServiceError (409) says so."""
        seen = job if isinstance(job, Job) else self.job(job)
        self._request("DELETE", f"/jobs/{seen.id}", params={"status": seen.status})

    def document(self, job: JobRef) -> dict[str, Any]:
        """The job's result document as the service builds it (the records so far while it
        runs), with its ``job`` entry (id, status, complete)."""
        document: dict[str, Any] = self._request("GET", f"/jobs/{_id(job)}/result").json()
        return document

    def result(self, job: JobRef) -> Any:
        """The job's result as the core returns it, from the records so far: its document read
        by the reader its study declares for the document's format
        (:func:`bogie.studies.registry.read`): a :class:`bogie.studies.sweep.SweepResult` for
        a sweep, a :class:`bogie.SimulationResult` for a simulation, a
        :class:`bogie.studies.analyze.Analysis` for an analysis, a
        :class:`bogie.studies.calibrate.Calibration` for a calibration (these three None
        before their result); the document itself, as the core's ``lyapunov_exponents`` and
        ``study.compute`` return it, for the Lyapunov exponents, the stationary solution
        and the continuation, whose results are documents."""
        document = self.document(job)
        document.pop("job", None)
        return registry.read(document)

    def stream(self, job: JobRef, after: int = 0) -> Iterator[dict[str, Any]]:
        """The job's records after the first ``after``, each once and in order, as they are
        computed, until the job ends (also when it had ended). A dropped connection is
        opened again with ``Last-Event-ID`` (``retries`` times without a record between)."""
        job_id, last, failures = _id(job), after, 0
        while True:
            try:
                with self._http.stream(
                    "GET",
                    f"/jobs/{job_id}/events",
                    headers={"Last-Event-ID": str(last)},
                    timeout=httpx2.Timeout(self._http.timeout.connect, read=self.stream_timeout),
                ) as response:
                    if response.status_code == 503 and failures < self.retries:
                        failures += 1  # too many streams open: retry when the service says
                        time.sleep(float(response.headers.get("Retry-After", 1)))
                        continue
                    _raise_for_status(response)
                    for event in server_sent_events(response.iter_lines()):
                        if event.get("event") == "end":
                            return
                        if event.get("event") == "record" and int(event["id"]) > last:
                            last, failures = int(event["id"]), 0
                            yield json.loads(event["data"])
            except (httpx2.TransportError, httpx2.DecodingError):
                pass  # dropped: reconnect below
            failures += 1  # the connection ended before the end event
            if failures > self.retries:
                raise ConnectionError(
                    f"the event stream of job {job_id} dropped {failures} "
                    f"times without a record (last record {last})"
                )
            time.sleep(min(0.1 * 2 ** (failures - 1), 2.0))


def server_sent_events(lines: Iterator[str]) -> Iterator[dict[str, str]]:
    """Server-Sent Events (``{"id", "event", "data"}``) from a stream's lines."""
    event: dict[str, str] = {}
    for line in lines:
        if not line:
            if event:
                yield event
            event = {}
        elif not line.startswith(":"):
            name, _, value = line.partition(":")
            value = value.removeprefix(" ")
            event[name] = f"{event[name]}\n{value}" if name == "data" and name in event else value


def _raise_for_status(response: httpx2.Response) -> None:
    if response.status_code < 400:
        return
    response.read()
    try:
        detail = response.json().get("detail", response.text)
    except (ValueError, AttributeError):
        detail = response.text
    raise ServiceError(
        response.status_code, detail, response.request.method, str(response.request.url)
    )
