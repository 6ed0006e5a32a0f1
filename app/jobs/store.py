"""Durable storage of jobs and of every record they produce, behind a small protocol with a real
implementation (SQLite, a file) and an in-memory one for tests.

Each record gets the next sequence number of its job (1, 2, ...): the id of its stream event, so
that a client reconnecting with ``Last-Event-ID: n`` gets exactly ``records_after(job, n)``.
Every write is committed before the call returns: a process killed afterwards loses nothing.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

from app.jobs.lifecycle import JobStatus


@dataclass(frozen=True)
class Job:
    """A job as stored: what to run (``spec``), where it stands, and its counters."""

    id: str
    kind: str
    spec: dict[str, Any]
    status: JobStatus = JobStatus.QUEUED
    created: float = field(default_factory=time.time)
    started: float | None = None
    finished: float | None = None
    error: str | None = None
    done: int = 0  # progress: units done (e.g. speeds) and in all
    total: int = 0
    records: int = 0  # records stored: the last event id


class UnknownJob(KeyError):
    """No job with that id."""


class JobStore(Protocol):
    def create(self, kind: str, spec: dict[str, Any], total: int = 0) -> Job: ...
    def get(self, job_id: str) -> Job: ...
    def list_jobs(self, status: JobStatus | None = None, kind: str | None = None,
             limit: int = 50, offset: int = 0) -> list[Job]: ...  # fmt: skip
    def update(self, job_id: str, **changes: Any) -> Job: ...
    def append(self, job_id: str, record: dict[str, Any], done: int | None = None,
               text: str | None = None) -> int: ...  # fmt: skip
    def records_after(self, job_id: str, after: int = 0) -> list[tuple[int, dict[str, Any]]]: ...
    def record_texts_after(self, job_id: str, after: int = 0) -> list[tuple[int, str]]: ...
    def delete(self, job_id: str) -> None: ...


class InMemoryJobStore:
    """The protocol on dictionaries (tests, and a server that needs no persistence)."""

    def __init__(self) -> None:
        self._jobs: dict[str, Job] = {}
        self._records: dict[str, list[dict[str, Any]]] = {}
        self._lock = threading.Lock()

    def create(self, kind: str, spec: dict[str, Any], total: int = 0) -> Job:
        job = Job(id=uuid.uuid4().hex, kind=kind, spec=spec, total=total)
        with self._lock:
            self._jobs[job.id] = job
            self._records[job.id] = []
        return job

    def get(self, job_id: str) -> Job:
        try:
            return self._jobs[job_id]
        except KeyError:
            raise UnknownJob(job_id) from None

    def list_jobs(self, status: JobStatus | None = None, kind: str | None = None,
             limit: int = 50, offset: int = 0) -> list[Job]:  # fmt: skip
        jobs = sorted(self._jobs.values(), key=lambda j: (-j.created, j.id))
        jobs = [j for j in jobs if (status is None or j.status == status)
                and (kind is None or j.kind == kind)]  # fmt: skip
        return jobs[offset : offset + limit]

    def update(self, job_id: str, **changes: Any) -> Job:
        if "status" in changes:
            changes["status"] = JobStatus(changes["status"])  # as the SQLite store reads it
        with self._lock:
            job = replace(self.get(job_id), **changes)
            self._jobs[job_id] = job
        return job

    def append(self, job_id: str, record: dict[str, Any], done: int | None = None,
               text: str | None = None) -> int:  # fmt: skip
        with self._lock:
            job = self.get(job_id)
            self._records[job_id].append(json.loads(text or json.dumps(record)))
            sequence = len(self._records[job_id])
            self._jobs[job_id] = replace(job, records=sequence,
                                         done=job.done if done is None else done)  # fmt: skip
        return sequence

    def records_after(self, job_id: str, after: int = 0) -> list[tuple[int, dict[str, Any]]]:
        self.get(job_id)
        return [(k + 1, r) for k, r in enumerate(self._records[job_id]) if k + 1 > after]

    def record_texts_after(self, job_id: str, after: int = 0) -> list[tuple[int, str]]:
        return [(k, json.dumps(r)) for k, r in self.records_after(job_id, after)]

    def delete(self, job_id: str) -> None:
        with self._lock:
            self.get(job_id)
            del self._jobs[job_id]
            del self._records[job_id]


_SCHEMA = """
CREATE TABLE IF NOT EXISTS jobs (
    id TEXT PRIMARY KEY, kind TEXT NOT NULL, spec TEXT NOT NULL, status TEXT NOT NULL,
    created REAL NOT NULL, started REAL, finished REAL, error TEXT,
    done INTEGER NOT NULL DEFAULT 0, total INTEGER NOT NULL DEFAULT 0,
    records INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE IF NOT EXISTS records (
    job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
    sequence INTEGER NOT NULL, payload TEXT NOT NULL, PRIMARY KEY (job_id, sequence)
);
CREATE INDEX IF NOT EXISTS jobs_by_status ON jobs (status, created);
"""
_COLUMNS = ("id", "kind", "spec", "status", "created", "started", "finished", "error", "done",
            "total", "records")  # fmt: skip


class SQLiteJobStore:
    """The protocol on an SQLite file (WAL journal; one connection per thread)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._local = threading.local()
        with self._connection() as db:
            db.executescript(_SCHEMA)

    @contextmanager
    def _connection(self) -> Iterator[sqlite3.Connection]:
        db = getattr(self._local, "db", None)
        if db is None:
            db = sqlite3.connect(self.path, timeout=30.0)
            db.execute("PRAGMA journal_mode=WAL")
            # A commit is in the WAL file (the OS's cache) before it returns: it survives the
            # process being killed; only an OS crash or power loss could lose the last ones.
            db.execute("PRAGMA synchronous=NORMAL")
            db.execute("PRAGMA foreign_keys=ON")
            self._local.db = db
        with db:  # one transaction, committed on leaving
            yield db

    @staticmethod
    def _job(row: tuple[Any, ...]) -> Job:
        data = dict(zip(_COLUMNS, row, strict=True))
        data["spec"] = json.loads(data["spec"])
        data["status"] = JobStatus(data["status"])
        return Job(**data)

    def create(self, kind: str, spec: dict[str, Any], total: int = 0) -> Job:
        job = Job(id=uuid.uuid4().hex, kind=kind, spec=spec, total=total)
        with self._connection() as db:
            db.execute(
                "INSERT INTO jobs (id, kind, spec, status, created, total) VALUES (?,?,?,?,?,?)",
                (job.id, kind, json.dumps(spec), job.status.value, job.created, total),
            )
        return job

    def get(self, job_id: str) -> Job:
        with self._connection() as db:
            row = db.execute(f"SELECT {', '.join(_COLUMNS)} FROM jobs WHERE id = ?",
                             (job_id,)).fetchone()  # fmt: skip
        if row is None:
            raise UnknownJob(job_id)
        return self._job(row)

    def list_jobs(self, status: JobStatus | None = None, kind: str | None = None,
             limit: int = 50, offset: int = 0) -> list[Job]:  # fmt: skip
        clauses, values = [], []
        if status is not None:
            clauses.append("status = ?")
            values.append(status.value)
        if kind is not None:
            clauses.append("kind = ?")
            values.append(kind)
        where = f"WHERE {' AND '.join(clauses)}" if clauses else ""
        with self._connection() as db:
            rows = db.execute(
                f"SELECT {', '.join(_COLUMNS)} FROM jobs {where} "
                "ORDER BY created DESC, id LIMIT ? OFFSET ?",
                (*values, limit, offset),
            ).fetchall()
        return [self._job(row) for row in rows]

    def update(self, job_id: str, **changes: Any) -> Job:
        unknown = set(changes) - set(_COLUMNS[3:])
        if unknown:
            raise ValueError(f"cannot update {sorted(unknown)}")
        values = {k: (v.value if isinstance(v, JobStatus) else v) for k, v in changes.items()}
        with self._connection() as db:
            cursor = db.execute(
                f"UPDATE jobs SET {', '.join(f'{k} = ?' for k in values)} WHERE id = ?",
                (*values.values(), job_id),
            )
        if cursor.rowcount == 0:
            raise UnknownJob(job_id)
        return self.get(job_id)

    def append(self, job_id: str, record: dict[str, Any], done: int | None = None,
               text: str | None = None) -> int:  # fmt: skip
        """Store ``record`` (``text``: its JSON, when the caller has it) as the job's next."""
        with self._connection() as db:
            row = db.execute("SELECT records, done FROM jobs WHERE id = ?", (job_id,)).fetchone()
            if row is None:
                raise UnknownJob(job_id)
            sequence = int(row[0]) + 1
            db.execute("INSERT INTO records (job_id, sequence, payload) VALUES (?,?,?)",
                       (job_id, sequence, text or json.dumps(record)))  # fmt: skip
            db.execute("UPDATE jobs SET records = ?, done = ? WHERE id = ?",
                       (sequence, row[1] if done is None else done, job_id))  # fmt: skip
        return sequence

    def records_after(self, job_id: str, after: int = 0) -> list[tuple[int, dict[str, Any]]]:
        return [(k, json.loads(text)) for k, text in self.record_texts_after(job_id, after)]

    def record_texts_after(self, job_id: str, after: int = 0) -> list[tuple[int, str]]:
        """The records after ``after`` as stored: their JSON text."""
        self.get(job_id)
        with self._connection() as db:
            rows = db.execute(
                "SELECT sequence, payload FROM records WHERE job_id = ? AND sequence > ? "
                "ORDER BY sequence",
                (job_id, after),
            ).fetchall()
        return [(int(sequence), str(payload)) for sequence, payload in rows]

    def delete(self, job_id: str) -> None:
        with self._connection() as db:
            cursor = db.execute("DELETE FROM jobs WHERE id = ?", (job_id,))
        if cursor.rowcount == 0:
            raise UnknownJob(job_id)
