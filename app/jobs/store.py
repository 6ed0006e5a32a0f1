"""Durable storage of jobs and of every record they produce, and of the users' parameter presets
(named parameter sets saved from the page: ``StoredPreset``), behind a small protocol with a real
implementation (SQLite, a file) and an in-memory one for tests.

Each record gets the next sequence number of its job (1, 2, ...): the id of its stream event, so
that a client reconnecting with ``Last-Event-ID: n`` gets exactly ``records_after(job, n)``.
Every write is committed before the call returns: a process killed afterwards loses nothing.

The SQLite store guards its file: one store (one server) at a time holds ``<database>.lock``
(a second one refuses to start, :class:`StoreLocked`); a file that is not a database or fails
``PRAGMA quick_check`` is moved aside at start (``<database>.corrupt-<time>``) and a fresh one
made; a row that cannot be read is shown as a failed job, never an error of the listing; a
full disk is :class:`StoreFull`.
"""

from __future__ import annotations

import fcntl
import json
import logging
import os
import sqlite3
import threading
import time
import uuid
import weakref
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

from app.jobs.lifecycle import JobStatus

log = logging.getLogger("bogie-lab.store")
HEALTH_BUSY_S = 5.0  # how long the health check waits for another write to finish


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
    starts: int = 0  # how often a server started it (a job that kills its server is not
    # resumed for ever: settings.max_resume_attempts)


@dataclass(frozen=True)
class StoredPreset:
    """A user's parameter preset as stored: every parameter's value (``BogieParams`` fields,
    validated by the caller) under a name."""

    name: str
    values: dict[str, Any]
    description: str = ""
    created: float = field(default_factory=time.time)


class UnknownJob(KeyError):
    """No job with that id."""


class UnknownPreset(KeyError):
    """No user preset with that name."""


class PresetExists(ValueError):
    """A user preset with that name is stored already."""


class StoreError(RuntimeError):
    """The store cannot do what was asked (its file is full, or held by another store)."""


class StoreFull(StoreError):
    """Nothing more can be written: the disk (or the database's size limit) is full."""


class StoreLocked(StoreError):
    """Another store, in this process or another, holds the database file."""


class JobStore(Protocol):
    def create(self, kind: str, spec: dict[str, Any], total: int = 0) -> Job: ...
    def get(self, job_id: str) -> Job: ...
    def list_jobs(self, status: JobStatus | None = None, kind: str | None = None,
             limit: int = 50, offset: int = 0) -> list[Job]: ...  # fmt: skip
    def update(self, job_id: str, **changes: Any) -> Job: ...
    def append(self, job_id: str, record: dict[str, Any], done: int | None = None,
               text: str | None = None) -> int: ...  # fmt: skip
    def records_after(self, job_id: str, after: int = 0) -> list[tuple[int, dict[str, Any]]]: ...
    def record_texts_after(self, job_id: str, after: int = 0,
                           limit: int | None = None) -> list[tuple[int, str]]: ...  # fmt: skip
    def delete(self, job_id: str) -> None: ...
    def count_jobs(self, status: JobStatus | None = None) -> int: ...
    def finished_jobs(self, before: float | None = None, limit: int = 100) -> list[Job]: ...
    def size_bytes(self) -> int: ...
    def vacuum(self) -> None: ...
    def check_writable(self) -> None: ...
    def close(self) -> None: ...
    def add_preset(self, preset: StoredPreset) -> StoredPreset: ...
    def get_preset(self, name: str) -> StoredPreset: ...
    def list_presets(self) -> list[StoredPreset]: ...
    def delete_preset(self, name: str) -> None: ...


class InMemoryJobStore:
    """The protocol on dictionaries (tests, and a server that needs no persistence)."""

    def __init__(self) -> None:
        self._jobs: dict[str, Job] = {}
        self._records: dict[str, list[dict[str, Any]]] = {}
        self._presets: dict[str, StoredPreset] = {}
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

    def record_texts_after(self, job_id: str, after: int = 0,
                           limit: int | None = None) -> list[tuple[int, str]]:  # fmt: skip
        texts = [(k, json.dumps(r)) for k, r in self.records_after(job_id, after)]
        return texts if limit is None else texts[:limit]

    def delete(self, job_id: str) -> None:
        with self._lock:
            self.get(job_id)
            del self._jobs[job_id]
            del self._records[job_id]

    def count_jobs(self, status: JobStatus | None = None) -> int:
        return sum(1 for job in list(self._jobs.values()) if status in (None, job.status))

    def finished_jobs(self, before: float | None = None, limit: int = 100) -> list[Job]:
        """Finished jobs (succeeded, failed, cancelled), the longest finished first; with
        ``before``, only those finished before that Unix time [s]."""
        jobs = sorted((j for j in list(self._jobs.values()) if j.status.finished),
                      key=lambda j: (_finish_time(j), j.id))  # fmt: skip
        return [j for j in jobs if before is None or _finish_time(j) < before][:limit]

    def size_bytes(self) -> int:
        return 0  # no file: the size limit never applies

    def vacuum(self) -> None:
        return None

    def check_writable(self) -> None:
        return None  # dictionaries always take a write

    def close(self) -> None:
        return None

    def add_preset(self, preset: StoredPreset) -> StoredPreset:
        """Store ``preset``; PresetExists if one has its name."""
        with self._lock:
            if preset.name in self._presets:
                raise PresetExists(preset.name)
            copy = json.loads(json.dumps(preset.values))  # (as a file gives it back)
            self._presets[preset.name] = replace(preset, values=copy)
        return self._presets[preset.name]

    def get_preset(self, name: str) -> StoredPreset:
        try:
            return self._presets[name]
        except KeyError:
            raise UnknownPreset(name) from None

    def list_presets(self) -> list[StoredPreset]:
        """The user presets by name."""
        return sorted(self._presets.values(), key=lambda preset: preset.name)

    def delete_preset(self, name: str) -> None:
        with self._lock:
            self.get_preset(name)
            del self._presets[name]


_SCHEMA = """
CREATE TABLE IF NOT EXISTS jobs (
    id TEXT PRIMARY KEY, kind TEXT NOT NULL, spec TEXT NOT NULL, status TEXT NOT NULL,
    created REAL NOT NULL, started REAL, finished REAL, error TEXT,
    done INTEGER NOT NULL DEFAULT 0, total INTEGER NOT NULL DEFAULT 0,
    records INTEGER NOT NULL DEFAULT 0, starts INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE IF NOT EXISTS records (
    job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
    sequence INTEGER NOT NULL, payload TEXT NOT NULL, PRIMARY KEY (job_id, sequence)
);
CREATE INDEX IF NOT EXISTS jobs_by_status ON jobs (status, created);
CREATE TABLE IF NOT EXISTS health (checked REAL NOT NULL, probe BLOB NOT NULL);
CREATE TABLE IF NOT EXISTS presets (
    name TEXT PRIMARY KEY, params TEXT NOT NULL, description TEXT NOT NULL DEFAULT '',
    created REAL NOT NULL
);
"""
# Tables added since the first release (health, presets) are made in older files at start by
# the schema's CREATE TABLE IF NOT EXISTS; columns added to a table, with their definitions,
# by ALTER TABLE:
_ADDED_COLUMNS = {"starts": "INTEGER NOT NULL DEFAULT 0"}
_COLUMNS = ("id", "kind", "spec", "status", "created", "started", "finished", "error", "done",
            "total", "records", "starts")  # fmt: skip
_FINISHED = tuple(s.value for s in JobStatus if s.finished)


def _finish_time(job: Job) -> float:
    """When a finished job finished (its creation, for a row that lacks the time)."""
    return job.finished if job.finished is not None else job.created


def _number(value: Any, name: str, optional: bool = False) -> Any:
    if (value is None and optional) or (isinstance(value, int | float)
                                        and not isinstance(value, bool)):  # fmt: skip
        return value
    raise ValueError(f"{name} is {value!r}, not a number")


def _stored_job(data: dict[str, Any]) -> Job:
    """The job of a row (``data``: by column); ValueError naming what is wrong with it."""
    try:
        spec = json.loads(data["spec"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"its spec is not JSON ({exc})") from None
    if not isinstance(spec, dict):
        raise ValueError(f"its spec is a JSON {type(spec).__name__}, not an object")
    if not isinstance(data["kind"], str) or not isinstance(data["error"], str | None):
        raise ValueError("its kind or error is not text")
    for name in ("done", "total", "records", "starts"):
        if not isinstance(data[name], int):
            raise ValueError(f"{name} is {data[name]!r}, not an integer")
    times = {name: _number(data[name], name, optional=name != "created")
             for name in ("created", "started", "finished")}  # fmt: skip
    fields: dict[str, Any] = data | times | {"spec": spec, "status": JobStatus(data["status"])}
    return Job(**fields)


def _unreadable_job(data: dict[str, Any], problem: str) -> Job:
    """What a row that cannot be read is shown as: a failed job saying why."""
    created = data["created"] if isinstance(data["created"], int | float) else 0.0
    return Job(id=str(data["id"]), kind=str(data["kind"]), spec={}, status=JobStatus.FAILED,
               created=float(created),
               error=f"the stored job cannot be read: {problem}")  # fmt: skip


def _lock_file(database: Path) -> int:
    """An open descriptor of ``<database>.lock``, locked (flock) until it is closed; raises
    StoreLocked naming the file when another holds it."""
    path = database.with_name(database.name + ".lock")
    descriptor = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        holder = os.pread(descriptor, 32, 0).decode(errors="replace").strip()
        os.close(descriptor)
        raise StoreLocked(
            f"the job store {database} is in use by another server (process "
            f"{holder or 'unknown'} holds {path}); stop it, or give this one another "
            "database (BOGIE_DATABASE)"
        ) from None
    os.ftruncate(descriptor, 0)
    os.pwrite(descriptor, f"{os.getpid()}\n".encode(), 0)
    return descriptor


def _check_database(path: Path) -> str | None:
    """What is wrong with the SQLite file at ``path`` (None: nothing, or no file yet)."""
    if not path.exists() or path.stat().st_size == 0:
        return None
    try:
        db = sqlite3.connect(path, timeout=30.0)
        try:
            rows = db.execute("PRAGMA quick_check").fetchall()
        finally:
            db.close()
    except sqlite3.DatabaseError as exc:  # "file is not a database", and the like
        return str(exc)
    problems = [str(row[0]) for row in rows if row[0] != "ok"]
    return "; ".join(problems[:5]) or None


def _move_aside(path: Path, problem: str) -> Path:
    """Rename the database (and its WAL and shared-memory files) to ``<name>.corrupt-<time>``."""
    stamp = time.strftime("%Y%m%dT%H%M%S")
    target = path.with_name(f"{path.name}.corrupt-{stamp}")
    number = 1
    while target.exists():
        number += 1
        target = path.with_name(f"{path.name}.corrupt-{stamp}-{number}")
    for suffix in ("-wal", "-shm", ""):
        part = path.with_name(path.name + suffix)
        if part.exists():
            part.rename(target.with_name(target.name + suffix))
    log.error("the job store %s is corrupt (%s): moved it to %s; starting with an empty store",
              path, problem, target)  # fmt: skip
    return target


class SQLiteJobStore:
    """The protocol on an SQLite file (WAL journal; one connection per thread), held by this
    store alone (``<database>.lock``) until :meth:`close`."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._local = threading.local()
        self._guard = threading.Lock()
        self._unlock = self._lock()
        problem = _check_database(self.path)
        if problem is not None:
            _move_aside(self.path, problem)
        with self._connection() as db:
            db.executescript(_SCHEMA)
            present = {row[1] for row in db.execute("PRAGMA table_info(jobs)")}
            for column, definition in _ADDED_COLUMNS.items():
                if column not in present:
                    db.execute(f"ALTER TABLE jobs ADD COLUMN {column} {definition}")
        self._fail_unreadable_jobs()

    def _lock(self) -> weakref.finalize:
        """Take the database's lock file; released by close(), or when the store is collected."""
        return weakref.finalize(self, os.close, _lock_file(self.path))

    def close(self) -> None:
        """Release the file (its lock, this thread's connection); a later call takes it again."""
        with self._guard:
            self._unlock()
        db = getattr(self._local, "db", None)
        if db is not None:
            db.close()
            self._local.db = None

    @contextmanager
    def _connection(self) -> Iterator[sqlite3.Connection]:
        if not self._unlock.alive:  # closed, and used again
            with self._guard:
                if not self._unlock.alive:
                    self._unlock = self._lock()
        db = getattr(self._local, "db", None)
        if db is None:
            db = sqlite3.connect(self.path, timeout=30.0)
            db.execute("PRAGMA journal_mode=WAL")
            # A commit is in the WAL file (the OS's cache) before it returns: it survives the
            # process being killed; only an OS crash or power loss could lose the last ones.
            db.execute("PRAGMA synchronous=NORMAL")
            db.execute("PRAGMA foreign_keys=ON")
            self._local.db = db
        try:
            with db:  # one transaction, committed on leaving
                yield db
        except sqlite3.OperationalError as exc:
            if exc.sqlite_errorcode == sqlite3.SQLITE_FULL:
                raise StoreFull(f"the job store {self.path} is full ({exc}); free some disk "
                                "space or delete finished jobs") from exc  # fmt: skip
            raise

    def _fail_unreadable_jobs(self) -> None:
        """Mark the unfinished jobs whose rows cannot be read as failed (the service would
        otherwise queue or resume them), logging each."""
        with self._connection() as db:
            marks = ", ".join("?" * len(_FINISHED))
            rows = db.execute(f"SELECT {', '.join(_COLUMNS)} FROM jobs "
                              f"WHERE status NOT IN ({marks})", _FINISHED).fetchall()  # fmt: skip
            for row in rows:
                data = dict(zip(_COLUMNS, row, strict=True))
                try:
                    _stored_job(data)
                except ValueError as exc:
                    job = _unreadable_job(data, str(exc))
                    log.error("job %s in %s cannot be read (%s): marked failed", job.id,
                              self.path, exc)  # fmt: skip
                    db.execute("UPDATE jobs SET status = ?, error = ?, finished = ? WHERE id = ?",
                               (job.status.value, job.error, time.time(), data["id"]))  # fmt: skip

    @staticmethod
    def _job(row: tuple[Any, ...]) -> Job:
        data = dict(zip(_COLUMNS, row, strict=True))
        try:
            return _stored_job(data)
        except ValueError as exc:  # shown as failed; a listing is never an error for one row
            log.warning("job %s cannot be read: %s", data["id"], exc)
            return _unreadable_job(data, str(exc))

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

    def count_jobs(self, status: JobStatus | None = None) -> int:
        """How many jobs (with ``status``) there are (an index count: no row is read)."""
        with self._connection() as db:
            if status is None:
                row = db.execute("SELECT count(*) FROM jobs").fetchone()
            else:
                row = db.execute("SELECT count(*) FROM jobs WHERE status = ?",
                                 (status.value,)).fetchone()  # fmt: skip
        return int(row[0])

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
            # The write lock before the read: a deferred transaction that read the count
            # while another connection appended could not write it (or would number twice).
            db.execute("BEGIN IMMEDIATE")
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

    def record_texts_after(self, job_id: str, after: int = 0,
                           limit: int | None = None) -> list[tuple[int, str]]:  # fmt: skip
        """The records after ``after`` as stored: their JSON text; the first ``limit`` of them
        (a page: the next one is after the last's sequence) when given."""
        self.get(job_id)
        with self._connection() as db:
            rows = db.execute(
                "SELECT sequence, payload FROM records WHERE job_id = ? AND sequence > ? "
                "ORDER BY sequence LIMIT ?",
                (job_id, after, -1 if limit is None else limit),
            ).fetchall()
        return [(int(sequence), str(payload)) for sequence, payload in rows]

    def delete(self, job_id: str) -> None:
        with self._connection() as db:
            cursor = db.execute("DELETE FROM jobs WHERE id = ?", (job_id,))
        if cursor.rowcount == 0:
            raise UnknownJob(job_id)

    def finished_jobs(self, before: float | None = None, limit: int = 100) -> list[Job]:
        """Finished jobs (succeeded, failed, cancelled), the longest finished first; with
        ``before``, only those finished before that Unix time [s]."""
        marks = ", ".join("?" * len(_FINISHED))
        at = "coalesce(finished, created)"
        where = f"status IN ({marks})" + ("" if before is None else f" AND {at} < ?")
        values = (*_FINISHED, *(() if before is None else (before,)))
        with self._connection() as db:
            rows = db.execute(
                f"SELECT {', '.join(_COLUMNS)} FROM jobs WHERE {where} ORDER BY {at}, id LIMIT ?",
                (*values, limit),
            ).fetchall()
        return [self._job(row) for row in rows]

    def size_bytes(self) -> int:
        """The bytes the database's data takes: its pages less the free ones (the size of the
        file after :meth:`vacuum`; a deletion lowers it at once)."""
        with self._connection() as db:
            pages = int(db.execute("PRAGMA page_count").fetchone()[0])
            free = int(db.execute("PRAGMA freelist_count").fetchone()[0])
            size = int(db.execute("PRAGMA page_size").fetchone()[0])
        return (pages - free) * size

    def vacuum(self) -> None:
        """Rewrite the file without its free pages (``VACUUM``), and empty the WAL into it, so
        that the file shrinks to :meth:`size_bytes`. Writers wait for it (it rewrites the
        whole file: seconds per gigabyte)."""
        with self._connection() as db:
            db.execute("VACUUM")
        with self._connection() as db:
            db.execute("PRAGMA wal_checkpoint(TRUNCATE)")

    def check_writable(self) -> None:
        """Write a probe row of one page (the room a record needs, so a file that cannot grow
        fails), read it back and commit, dropping the previous probe; StoreFull when the
        store is full, StoreError saying why for any other failure (a read-only or corrupt
        file, a write lock held for over HEALTH_BUSY_S)."""
        checked = time.time()
        try:
            with self._connection() as db:
                db.execute(f"PRAGMA busy_timeout = {int(HEALTH_BUSY_S * 1000)}")
                try:
                    db.execute("BEGIN IMMEDIATE")
                    page = int(db.execute("PRAGMA page_size").fetchone()[0])
                    probe = db.execute("INSERT INTO health (checked, probe) VALUES (?, "
                                       "zeroblob(?))", (checked, page)).lastrowid  # fmt: skip
                    row = db.execute("SELECT checked, length(probe) FROM health WHERE rowid = ?",
                                     (probe,)).fetchone()  # fmt: skip
                    if row != (checked, page):
                        raise StoreError(f"the job store {self.path} did not read back what "
                                         f"was written: {row!r}")  # fmt: skip
                    db.execute("DELETE FROM health WHERE rowid <> ?", (probe,))
                finally:
                    db.execute("PRAGMA busy_timeout = 30000")  # (sqlite3.connect's timeout)
        except sqlite3.Error as exc:
            raise StoreError(f"the job store {self.path} cannot be written ({exc})") from exc

    def add_preset(self, preset: StoredPreset) -> StoredPreset:
        """Store ``preset``; PresetExists if one has its name (the primary key decides, so
        of two clients saving one name at once one gets it)."""
        try:
            with self._connection() as db:
                db.execute("INSERT INTO presets (name, params, description, created) "
                           "VALUES (?,?,?,?)", (preset.name, json.dumps(preset.values),
                                                preset.description, preset.created))  # fmt: skip
        except sqlite3.IntegrityError:
            raise PresetExists(preset.name) from None
        return self.get_preset(preset.name)

    def get_preset(self, name: str) -> StoredPreset:
        with self._connection() as db:
            row = db.execute("SELECT name, params, description, created FROM presets "
                             "WHERE name = ?", (name,)).fetchone()  # fmt: skip
        if row is None:
            raise UnknownPreset(name)
        return _stored_preset(row)

    def list_presets(self) -> list[StoredPreset]:
        """The user presets by name."""
        with self._connection() as db:
            rows = db.execute("SELECT name, params, description, created FROM presets "
                              "ORDER BY name").fetchall()  # fmt: skip
        return [_stored_preset(row) for row in rows]

    def delete_preset(self, name: str) -> None:
        with self._connection() as db:
            cursor = db.execute("DELETE FROM presets WHERE name = ?", (name,))
        if cursor.rowcount == 0:
            raise UnknownPreset(name)


def _stored_preset(row: tuple[Any, ...]) -> StoredPreset:
    name, params, description, created = row
    return StoredPreset(name=str(name), values=json.loads(params), description=str(description),
                        created=float(created))  # fmt: skip
