"""A job's full result, built from its stored records by its study: the study's versioned
JSON document (the same the CLI writes) with a ``job`` entry, and its CSV. A running job's
result holds the records so far.

A study whose document lists its records (:class:`bogie.studies.registry.ListedRecords`: a
sweep's, a continuation's, a calibration's) is written record by record: its frame (every
other entry) from light records first, then the listed records a page at a time between the
frame's two halves, byte for byte the document assembled whole; the others are assembled."""

from __future__ import annotations

import json
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict

from app.jobs.lifecycle import JobStatus
from app.jobs.specs import parse_spec
from app.jobs.store import Job
from bogie.studies import registry


class JobHeader(BaseModel):
    """The job a result is of, as it was when the result was read: the ``job`` entry."""

    model_config = ConfigDict(extra="forbid")

    id: str
    kind: str
    status: JobStatus
    complete: bool  # succeeded: the result is whole
    records: int  # the records it holds


def _job_header(job: Job) -> dict[str, Any]:
    header = JobHeader(
        id=job.id,
        kind=job.kind,
        status=job.status,
        complete=job.status.value == "succeeded",
        records=job.records,
    )
    return header.model_dump(mode="json")


def result_document(job: Job, records: list[dict[str, Any]]) -> dict[str, Any]:
    """The result as one JSON document, with a ``job`` entry (id, status, complete)."""
    document = registry.get(job.kind).document(parse_spec(job.spec), records)
    return {**document, "job": _job_header(job)}


def result_csv(job: Job, records: list[dict[str, Any]]) -> str:
    """The points as CSV: section points (sweep, analysis), branch points (continuation),
    running estimates (lyapunov), evaluations (calibration)."""
    study = registry.get(job.kind)
    return study.csv(parse_spec(job.spec), records) if study.csv else ""


Format = Literal["json", "csv"]
PART_BYTES = 1 << 16  # a result goes out in parts of 64 KiB


def _json(value: Any) -> bytes:
    # As Starlette's JSONResponse writes it.
    return json.dumps(
        value, ensure_ascii=False, allow_nan=False, indent=None, separators=(",", ":")
    ).encode()


def render(job: Job, records: list[dict[str, Any]], format: Format) -> bytes:
    """The body of ``/result`` assembled whole: the document as JSON, or the CSV."""
    if format == "csv":
        return result_csv(job, records).encode()
    return _json(result_document(job, records))


def parts(body: bytes) -> Iterator[bytes]:
    view = memoryview(body)
    for start in range(0, len(body), PART_BYTES):
        yield bytes(view[start : start + PART_BYTES])


def written_by_record(job: Job, format: Format) -> bool:
    """Whether this result is written record by record (else assembled whole)."""
    return format == "json" and registry.get(job.kind).listed is not None


class ResultChanged(RuntimeError):
    """The job's records went (it was deleted) while its result was being written."""


Page = Callable[[int], tuple[int, list[dict[str, Any]]]]


def page_reader(
    read_texts: Callable[[str, int, int], list[tuple[int, str]]], job: Job, size: int
) -> Page:
    """``read(after)``: the last sequence and the records of the next page of at most
    ``size`` of the job's first ``job.records`` (those its ``job`` entry counts), read with
    ``read_texts(job_id, after, limit)``; :class:`ResultChanged` if the store has fewer."""

    def read(after: int) -> tuple[int, list[dict[str, Any]]]:
        texts = read_texts(job.id, after, min(size, job.records - after))
        if not texts:
            raise ResultChanged(f"the records of job {job.id} went while its result was written")
        return texts[-1][0], [json.loads(text) for _, text in texts]

    return read


def frame(job: Job, read: Page) -> tuple[bytes, bytes]:
    """The document before its listed records (to its ``[``) and after them (from its
    ``]``), built from the light records, read page by page."""
    listed = registry.get(job.kind).listed
    assert listed is not None
    light: list[dict[str, Any]] = []
    after = 0
    while after < job.records:
        after, records = read(after)
        light += [listed.light(r) for r in records]
    document = result_document(job, light)
    document[listed.key] = _SLOT
    head, slot, tail = _json(document).partition(_json(_SLOT))
    assert slot and _json(_SLOT) not in tail
    return head + b"[", b"]" + tail


_SLOT = "\x00the listed records\x00"  # (a text no document holds)


def listed_entries(job: Job, options: Any, records: list[dict[str, Any]]) -> list[bytes]:
    """The held ones of these records, each as the document of ``options`` (the job's
    parsed spec) lists it."""
    listed = registry.get(job.kind).listed
    assert listed is not None
    return [_json(listed.entry(options, r)) for r in records if listed.holds(r)]


class Parts:
    """Bytes added in any sizes, given back in parts of PART_BYTES (the last one shorter)."""

    def __init__(self) -> None:
        self._buffer = bytearray()

    def add(self, data: bytes) -> Iterator[bytes]:
        self._buffer += data
        whole = len(self._buffer) // PART_BYTES * PART_BYTES
        view = memoryview(self._buffer)
        parts = [bytes(view[k : k + PART_BYTES]) for k in range(0, whole, PART_BYTES)]
        view.release()
        del self._buffer[:whole]  # (once: the rest moves to the front once)
        yield from parts

    def rest(self) -> Iterator[bytes]:
        if self._buffer:
            yield bytes(self._buffer)


class RenderedResults:
    """Finished jobs' rendered results, kept up to ``max_bytes`` in all (the least recently
    used dropped first): a finished job's result never changes, so many readers of one job
    (a shared link, a dashboard open in a class) cost one assembly from its records."""

    def __init__(self, max_bytes: int) -> None:
        self.max_bytes, self._bytes = max_bytes, 0
        self._kept: OrderedDict[tuple[str, int, str], bytes] = OrderedDict()
        self._lock = threading.Lock()

    @staticmethod
    def key(job: Job, format: Format) -> tuple[str, int, str] | None:
        """The key of a finished job's rendering; None for one that may still change."""
        return (job.id, job.records, format) if job.status.finished else None

    def get(self, key: tuple[str, int, str] | None) -> bytes | None:
        if key is None:
            return None
        with self._lock:
            body = self._kept.get(key)
            if body is not None:
                self._kept.move_to_end(key)
            return body

    def forget(self, job_id: str) -> None:
        """Drop a deleted job's renderings (deleted means gone, from memory too)."""
        with self._lock:
            for key in [k for k in self._kept if k[0] == job_id]:
                self._bytes -= len(self._kept.pop(key))

    def put(self, key: tuple[str, int, str] | None, body: bytes) -> None:
        if key is None or len(body) > self.max_bytes:
            return
        with self._lock:
            if key not in self._kept:
                self._kept[key], self._bytes = body, self._bytes + len(body)
            while self._bytes > self.max_bytes:
                self._bytes -= len(self._kept.popitem(last=False)[1])
