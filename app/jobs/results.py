"""A job's full result, assembled from its stored records by its study: the study's versioned
JSON document (the same the CLI writes) with a ``job`` entry, and its CSV. A running job's
result holds the records so far."""

from __future__ import annotations

import json
import threading
from collections import OrderedDict
from collections.abc import Iterator
from typing import Any, Literal

from app.jobs.specs import parse_spec
from app.jobs.store import Job
from bogie.studies import registry


def _job_header(job: Job) -> dict[str, Any]:
    return {"id": job.id, "kind": job.kind, "status": job.status.value,
            "complete": job.status.value == "succeeded", "records": job.records}  # fmt: skip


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


def render(job: Job, records: list[dict[str, Any]], format: Format) -> bytes:
    """The body of ``/result``: the document as JSON (as Starlette's JSONResponse writes it),
    or the CSV."""
    if format == "csv":
        return result_csv(job, records).encode()
    document = result_document(job, records)
    return json.dumps(document, ensure_ascii=False, allow_nan=False, indent=None,
                      separators=(",", ":")).encode()  # fmt: skip


def parts(body: bytes) -> Iterator[bytes]:
    view = memoryview(body)
    for start in range(0, len(body), PART_BYTES):
        yield bytes(view[start : start + PART_BYTES])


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
