"""The jobs service: queues jobs, runs them on job threads that feed the worker pool, stores
every record as it is produced and publishes it to the job's listeners. The routes call this,
never the science.

Decisions come from the lifecycle state machine (``app.jobs.lifecycle``); this module carries
out its actions. Policy:

- Every submission is a new job (identical submissions are computed again: a result is cheap
  next to the confusion of jobs that share records).
- ``DELETE`` cancels a queued, running or interrupted job (its records stay); a finished job is
  deleted with its records. A delete that names the status its caller saw is done only in it
  (409 otherwise): a cancel that comes after its job finished deletes nothing.
- On start, jobs a stopped or killed server left running are marked interrupted, and resumed
  after their last stored record when ``settings.resume_interrupted`` (the default); otherwise
  ``resume`` does it on request. Queued jobs are queued again. A job a killed server left
  running after ``settings.max_resume_attempts`` starts is failed instead (a job that kills
  its server would otherwise do it on every start).
- The queue's limit counts the queued jobs in the store: a cancelled one frees its place at once.
- A store that fails while a job runs (a full disk) fails the job: stored with the reason if
  the store takes it, else kept here (and written at stop); its streams end either way.
- Retention (``maintain``, every ``settings.maintenance_interval_s`` on a thread of its own):
  finished jobs are deleted ``settings.job_ttl_days`` after they finished, and, while the
  store holds more than ``settings.max_database_bytes``, the longest finished first; queued,
  running and interrupted jobs never. Then the file is compacted (``VACUUM``).
"""

from __future__ import annotations

import json
import logging
import math
import queue
import sqlite3
import threading
import time
from dataclasses import replace
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict

from app.jobs.hub import EventHub, Published
from app.jobs.lifecycle import Action, Event, InvalidTransition, JobStatus, transition
from app.jobs.pool import CpuBudgetSpent
from app.jobs.runners import run_job
from app.jobs.specs import parse_spec
from app.jobs.store import Job, JobStore, StoreError, StoreFull, UnknownJob
from app.settings import Settings
from bogie.dynamics.executors import Cancelled, Executor
from bogie.studies import registry
from bogie.studies.registry import Cost

log = logging.getLogger("bogie-lab.jobs")


class ServiceBusy(RuntimeError):
    """The queue is full."""


STORE_RETRY_AFTER_S = 30  # a client refused for a store that takes no write may try again then


def store_trouble(exc: StoreError) -> str:
    """What a client is told of a store that takes no write (the health check, a refused
    request): the reason, without a path (the log has it)."""
    if isinstance(exc, StoreFull):
        return "the job store is full: free some disk space or delete finished jobs"
    cause = exc.__cause__ if isinstance(exc.__cause__, sqlite3.Error) else type(exc).__name__
    return f"the job store cannot be written ({cause})"


def finite_json(value: Any) -> Any:
    """``value`` with non-finite floats replaced by None (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_json(v) for v in value]
    return value


class EndEvent(BaseModel):
    """The last event of a job's stream: how the job ended ("deleted": it went meanwhile)."""

    model_config = ConfigDict(extra="forbid")

    status: JobStatus | Literal["deleted"]
    records: int
    error: str | None


def end_event(job: Job | None) -> str:
    """The JSON of a stream's final event: how the job ended (None: it was deleted)."""
    if job is None:
        return json.dumps(EndEvent(status="deleted", records=0, error=None).model_dump())
    return json.dumps(
        EndEvent(status=job.status, records=job.records, error=job.error).model_dump(mode="json")
    )


def cpu_budget(estimate: float, settings: Settings) -> float | None:
    """The CPU seconds one task of a job estimated at ``estimate`` CPU seconds (the study's
    cost model) may use, the worker pool ending it past them: ``cpu_budget_factor`` times the
    estimate, at least ``cpu_budget_floor_s``, at most ``job_deadline_s`` (one task's CPU time
    cannot outrun the job's wall time: a budget above the deadline would never act); None
    without a factor or an estimate."""
    if not settings.cpu_budget_factor or not estimate:
        return None
    budget = max(settings.cpu_budget_factor * estimate, settings.cpu_budget_floor_s)
    return budget if settings.job_deadline_s is None else min(budget, settings.job_deadline_s)


class _StoppableExecutor:
    """The pool, with the job's stop event given to every stream (so a cancelled job's
    workers stop even while a task has no item to yield)."""

    def __init__(
        self, executor: Executor, stop: threading.Event, cpu_seconds: float | None = None
    ) -> None:
        self._executor, self._stop, self._cpu_seconds = executor, stop, cpu_seconds

    @property
    def workers(self) -> int:
        return self._executor.workers

    def stream(self, tasks: Any) -> Any:
        if getattr(self._executor, "takes_stop", False):  # the worker pool, Dask
            budget = (
                {"cpu_seconds": self._cpu_seconds}
                if getattr(self._executor, "takes_cpu_budget", False)
                else {}
            )
            return self._executor.stream(tasks, stop=self._stop, **budget)  # type: ignore[call-arg]
        return self._checked(self._executor.stream(tasks))  # checked between items

    def _checked(self, items: Any) -> Any:
        for item in items:
            if self._stop.is_set():
                raise Cancelled
            yield item

    def close(self) -> None:
        return None


class JobService:
    """Jobs on ``store``, computed on ``executor``, published on ``hub``."""

    def __init__(
        self, store: JobStore, executor: Executor, settings: Settings, hub: EventHub | None = None
    ) -> None:
        self.store, self.executor, self.settings = store, executor, settings
        self.hub = hub or EventHub()
        self._queue: queue.Queue[str | None] = queue.Queue()
        self._stops: dict[str, threading.Event] = {}
        # A job submitted here: its validated request and its cost, for its run to take (a
        # request is read once per use: its submission, or a resume after a restart).
        self._prepared: dict[str, tuple[Any, Cost]] = {}
        self._lock = threading.RLock()  # status changes and record appends
        self._threads: list[threading.Thread] = []
        self._closing = False
        # Jobs that failed when the store could not record it (a full disk), as they ended:
        # shown instead of the stored row, written when the store takes it.
        self._unstored: dict[str, Job] = {}
        self._halt = threading.Event()  # set: the maintenance thread stops
        self._maintenance: threading.Thread | None = None

    # -- lifecycle of the service ---------------------------------------------------------

    def start(self) -> None:
        """Recover what a previous server left, then start the job threads."""
        everything = 1 << 62
        for job in self.store.list_jobs(JobStatus.RUNNING, limit=everything):
            if job.status is not JobStatus.RUNNING:
                continue  # a row the store could not read: shown as failed
            if self.settings.resume_interrupted and job.starts >= self.settings.max_resume_attempts:
                reason = (
                    f"the server stopped {job.starts} times while running this job; it is "
                    "not resumed again (BOGIE_MAX_RESUME_ATTEMPTS)"
                )
                self._apply(job, Event.FAIL, finished=time.time(), error=reason)
                log.error("job %s failed: %s", job.id, reason)
                continue
            self._apply(job, Event.INTERRUPT)
            log.warning("job %s was interrupted by a server stop", job.id)
        if self.settings.resume_interrupted:
            for job in self.store.list_jobs(JobStatus.INTERRUPTED, limit=everything):
                self._apply(job, Event.RESUME)
        for job in reversed(self.store.list_jobs(JobStatus.QUEUED, limit=everything)):
            self._queue.put(job.id)
        for number in range(self.settings.max_running_jobs):
            thread = threading.Thread(target=self._work, name=f"job-{number}", daemon=True)
            thread.start()
            self._threads.append(thread)
        self._halt.clear()
        self._maintenance = threading.Thread(
            target=self._maintain_periodically, name="maintenance", daemon=True
        )
        self._maintenance.start()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop the job threads; running jobs become interrupted (resumed on the next start)."""
        self._halt.set()
        if self._maintenance is not None:
            self._maintenance.join(timeout)  # (a VACUUM under way finishes first)
            self._maintenance = None
        with self._lock:
            self._closing = True
            for job_id, stop in list(self._stops.items()):
                stop.set()
                try:
                    job = self.store.get(job_id)
                    if job.status is JobStatus.RUNNING:  # not one just cancelled or failed
                        self._apply(job, Event.INTERRUPT)
                except Exception as exc:  # the store fails: the next start finds it running
                    log.error("job %s: its interruption could not be stored: %s", job_id, exc)
        for _ in self._threads:
            self._queue.put(None)
        deadline = time.monotonic() + timeout
        for thread in self._threads:
            thread.join(max(0.0, deadline - time.monotonic()))
        self._threads.clear()
        self._store_unstored()
        self.store.close()

    def _store_unstored(self) -> None:
        """Write the failures the store could not take when they happened (if it takes them
        now; else the next start finds the jobs running, and resumes them)."""
        with self._lock:
            for job_id, job in list(self._unstored.items()):
                try:
                    self.store.update(
                        job_id, status=job.status, error=job.error, finished=job.finished
                    )
                except UnknownJob:
                    pass
                except Exception as exc:
                    log.error("job %s: its failure could not be stored: %s", job_id, exc)
                    continue
                del self._unstored[job_id]

    # -- what the routes call -------------------------------------------------------------

    def cost(self, kind: str, options: Any) -> Cost:
        """The study's estimate of what a job of ``kind`` costs on this service's workers
        (its limits and its tasks' CPU budget are read from it)."""
        return registry.get(kind).cost(options, self.executor.workers)

    def submit(self, kind: str, options: Any, cost: Cost | None = None) -> Job:
        """Store and queue a job of study ``kind`` with its validated ``options`` (the study's
        options model: ``app.jobs.specs.options_of`` of a request; ``cost``: its :meth:`cost`,
        when the caller has it): one row, written at once, and no study code (a calibration's
        first evaluation is the job's first record, made on the pool as the job runs).
        ServiceBusy when the queue is full."""
        cost = cost or self.cost(kind, options)
        spec = {"kind": kind, **options.model_dump(mode="json")}
        with self._lock:  # the count and the new job together
            self._check_queue()
            job = self.store.create(kind, spec, total=cost.progress)
            self._prepared[job.id] = (options, cost)
        self._queue.put(job.id)
        return job

    def _check_queue(self) -> None:
        """ServiceBusy if ``settings.max_queued_jobs`` jobs are queued (counted in the store:
        a cancelled or deleted job left in the queue holds no place)."""
        waiting = self.store.count_jobs(JobStatus.QUEUED)
        if waiting >= self.settings.max_queued_jobs:
            raise ServiceBusy(f"{waiting} jobs are waiting; try again later")

    def store_problem(self) -> str | None:
        """What keeps the store from taking a write (a full disk, a read-only or corrupt
        file), found by writing and reading a probe; None when it takes one. The answer is
        public (the health check needs no token): it names no path; the log has the rest."""
        try:
            self.store.check_writable()
        except StoreError as exc:
            log.error("health check of the job store %s: %s", self.settings.database, exc)
            return store_trouble(exc)
        return None

    def kernels(self) -> dict[str, Any] | None:
        """The executor's warm-up (``WorkerPool.warm_up_progress``), None if it has none."""
        progress = getattr(self.executor, "warm_up_progress", None)
        return progress() if progress is not None else None

    def get(self, job_id: str) -> Job:
        return self._unstored.get(job_id) or self.store.get(job_id)

    def list_jobs(
        self, status: JobStatus | None, kind: str | None, limit: int, offset: int
    ) -> list[Job]:
        found = self.store.list_jobs(status, kind, limit, offset)
        return [self._unstored.get(job.id, job) for job in found]

    def records_after(self, job_id: str, after: int) -> list[tuple[int, dict[str, Any]]]:
        return self.store.records_after(job_id, after)

    def record_texts_after(
        self, job_id: str, after: int, limit: int | None = None
    ) -> list[tuple[int, str]]:
        return self.store.record_texts_after(job_id, after, limit)

    def cancel(self, job_id: str) -> Job:
        """Cancel a queued, running or interrupted job (InvalidTransition otherwise)."""
        with self._lock:
            return self._apply(self.get(job_id), Event.CANCEL, finished=time.time())

    def delete(self, job_id: str, seen: JobStatus | None = None) -> Job | None:
        """Cancel an unfinished job (returned), or delete a finished one (None). With
        ``seen`` (the status the caller saw) only a job still in it: InvalidTransition
        otherwise, and nothing is done (a cancel that comes after the job finished must not
        delete its records). Without it, only a cancel: a finished job's records are deleted
        only when the caller names the status it saw them in."""
        with self._lock:
            job = self.get(job_id)
            if seen is not None and job.status is not seen:
                raise InvalidTransition(
                    f"the job is {job.status.value}, not {seen.value}: nothing was done"
                )
            if seen is None and job.status.finished:
                raise InvalidTransition(
                    f"the job is {job.status.value}: to delete it with its records, name the "
                    f"status you saw (?status={job.status.value}); nothing was done"
                )
            if not job.status.finished:
                return self._apply(job, Event.CANCEL, finished=time.time())
            self.store.delete(job_id)
            self._unstored.pop(job_id, None)
        self.hub.publish(job_id, Published(job.records, end_event(None), end=True))
        return None

    def maintain(self) -> list[str]:
        """Retention, once: delete the finished jobs (with their records) that finished over
        ``settings.job_ttl_days`` ago, then, while the store holds more than
        ``settings.max_database_bytes``, the longest finished ones; ``VACUUM`` the store if
        any went. Their listeners get the end event of a deleted job. Returns their ids."""
        ttl, limit = self.settings.job_ttl_days, self.settings.max_database_bytes
        removed: list[Job] = []
        expired = 0
        with self._lock:  # (the job threads' appends wait for the VACUUM, not time out)
            if ttl is not None:
                cutoff = time.time() - ttl * 86_400.0
                while batch := self.store.finished_jobs(before=cutoff, limit=100):
                    removed += [job for job in batch if self._remove(job)]
                expired = len(removed)
            if limit is not None:
                while (size := self.store.size_bytes()) > limit:
                    oldest = self.store.finished_jobs(limit=10)
                    if not oldest:
                        log.warning(
                            "retention: the job store holds %d bytes, over its limit of "
                            "%d (BOGIE_MAX_DATABASE_BYTES), in unfinished jobs only",
                            size,
                            limit,
                        )
                        break
                    for job in oldest:
                        if self._remove(job):
                            removed.append(job)
                        if self.store.size_bytes() <= limit:
                            break
            if removed:
                self.store.vacuum()
        for job in removed:
            self.hub.publish(job.id, Published(job.records, end_event(None), end=True))
        if removed:
            log.info(
                "retention: deleted %d finished jobs (%d past %s days, %d over %s bytes), "
                "the store now holds %d bytes: %s",
                len(removed),
                expired,
                ttl,
                len(removed) - expired,
                limit,
                self.store.size_bytes(),
                " ".join(job.id for job in removed),
            )
        return [job.id for job in removed]

    def _remove(self, job: Job) -> bool:
        """Delete a finished job from the store (False: it was gone already)."""
        try:
            self.store.delete(job.id)
        except UnknownJob:
            return False
        self._unstored.pop(job.id, None)
        return True

    def _maintain_periodically(self) -> None:
        while True:
            try:
                self.maintain()
            except Exception:  # the store fails (a full disk): tried again next time
                log.exception("retention failed")
            if self._halt.wait(self.settings.maintenance_interval_s):
                return

    def resume(self, job_id: str) -> Job:
        """Queue an interrupted job again; it continues after its last stored record."""
        with self._lock:
            return self._apply(self.store.get(job_id), Event.RESUME)

    # -- inside ---------------------------------------------------------------------------

    def _apply(self, job: Job, event: Event, **changes: Any) -> Job:
        """Carry out ``event`` on ``job``: the new status and the state machine's actions."""
        with self._lock:
            step = transition(job.status, event)
            job = self.store.update(job.id, status=step.status, **changes)
            self._unstored.pop(job.id, None)
            for action in step.actions:
                if action is Action.STOP_WORKER and job.id in self._stops:
                    self._stops[job.id].set()
                elif action is Action.CLOSE_STREAMS:
                    self.hub.publish(job.id, Published(job.records, end_event(job), end=True))
                elif action is Action.ENQUEUE:
                    self._queue.put(job.id)
            return job

    def _work(self) -> None:
        # Jobs stay queued until the executor's kernels are warm (they would compile them).
        warm = getattr(self.executor, "wait_warm", None)
        while warm is not None and not warm(0.2) and not self._closing:
            pass
        while (job_id := self._queue.get()) is not None:
            try:
                self._run(job_id)
            except Exception:  # the job's failure is stored by _run; this is a bug
                log.exception("job %s: the service failed", job_id)

    def _run(self, job_id: str) -> None:
        stop = threading.Event()
        with self._lock:
            prepared = self._prepared.pop(job_id, None)
            try:
                job = self.store.get(job_id)
            except KeyError:
                return  # deleted while queued
            if job.status is not JobStatus.QUEUED or self._closing:
                return  # cancelled while queued, or the server stops
            self._stops[job_id] = stop
            # Started under the same lock as the check above: a job queued twice (resumed
            # and queued again at start) runs once.
            try:
                job = self._apply(
                    job,
                    Event.START,
                    started=job.started or time.time(),
                    error=None,
                    starts=job.starts + 1,
                )
            except Exception as exc:  # the store did not take the start (a full disk)
                self._stops.pop(job_id, None)
                log.info("job %s could not start: %s", job_id, exc)
                self._fail(job_id, f"{type(exc).__name__}: {exc}")
                return
        deadline = self._deadline(job_id, stop)
        try:
            self._produce(job, stop, prepared)
        except Cancelled:
            pass
        except CpuBudgetSpent as exc:
            with self._lock:
                if not stop.is_set():
                    self._fail(
                        job_id,
                        f"{exc}: {self.settings.cpu_budget_factor:g} times the "
                        "job's estimated CPU time, at least "
                        f"{self.settings.cpu_budget_floor_s:g} s, at most the deadline "
                        "(BOGIE_CPU_BUDGET_FACTOR, BOGIE_CPU_BUDGET_FLOOR_S, "
                        "BOGIE_JOB_DEADLINE_S); its records are kept",
                    )
        except Exception as exc:  # a failed job is data; the server goes on
            log.info("job %s failed: %s", job_id, exc)
            with self._lock:
                if not stop.is_set():
                    self._fail(job_id, f"{type(exc).__name__}: {exc}")
        else:
            with self._lock:
                if not stop.is_set():
                    try:
                        job = self.store.get(job_id)
                        self._apply(
                            job,
                            Event.FINISH,
                            finished=time.time(),
                            total=job.records,
                            done=job.records,
                        )
                    except Exception as exc:  # the store failed (a full disk)
                        self._fail(job_id, f"{type(exc).__name__}: {exc}")
        finally:
            if deadline is not None:
                deadline.cancel()
            with self._lock:
                self._stops.pop(job_id, None)

    def cpu_budget(self, job: Job) -> float | None:
        """The CPU seconds one task of ``job`` may use (see :func:`cpu_budget`)."""
        _, cost = self._prepared.get(job.id) or self._read(job)
        return cpu_budget(cost.cpu_seconds, self.settings)

    def _read(self, job: Job) -> tuple[Any, Cost]:
        """The request of a stored job, validated, and its cost (a job not submitted here)."""
        options = parse_spec(job.spec)
        return options, self.cost(job.kind, options)

    def _deadline(self, job_id: str, stop: threading.Event) -> threading.Timer | None:
        """A timer that stops and fails the job once it has run ``job_deadline_s`` (its
        records are kept); None without a deadline."""
        seconds = self.settings.job_deadline_s
        if seconds is None:
            return None

        def expire() -> None:
            with self._lock:
                if not stop.is_set():
                    log.warning("job %s ran past its deadline of %g s", job_id, seconds)
                    self._fail(
                        job_id,
                        f"the job ran past its deadline of {seconds:g} s "
                        "(BOGIE_JOB_DEADLINE_S); its records are kept",
                    )
                    stop.set()

        timer = threading.Timer(seconds, expire)
        timer.daemon = True
        timer.start()
        return timer

    def _fail(self, job_id: str, error: str) -> None:
        """Fail the job with ``error``: in the store if it takes it, else here (see
        ``_unstored``); its streams end either way."""
        with self._lock:
            try:
                job = self.store.get(job_id)
            except UnknownJob:
                return
            except Exception as exc:
                job = self._unstored.get(job_id) or Job(id=job_id, kind="", spec={})
                log.error("job %s: the store cannot be read: %s", job_id, exc)
            if job.status.finished:
                return
            finished = time.time()
            try:
                if job.status is JobStatus.RUNNING:
                    self._apply(job, Event.FAIL, finished=finished, error=error)
                    return
                # It could not start (the store did not take its start): failed as it stands.
                job = self.store.update(
                    job_id, status=JobStatus.FAILED, finished=finished, error=error
                )
                self._unstored.pop(job_id, None)
                self.hub.publish(job_id, Published(job.records, end_event(job), end=True))
                return
            except Exception as exc:
                log.error(
                    "job %s failed (%s), and the store cannot record it: %s", job_id, error, exc
                )
                error = f"{error} (not stored: {type(exc).__name__}: {exc})"
            job = replace(job, status=JobStatus.FAILED, finished=finished, error=error)
            self._unstored[job_id] = job
            self.hub.publish(job_id, Published(job.records, end_event(job), end=True))

    def _produce(
        self, job: Job, stop: threading.Event, prepared: tuple[Any, Cost] | None = None
    ) -> None:
        stored = [record for _, record in self.store.records_after(job.id)]
        produced = len(stored)  # progress: one unit a record
        options, cost = prepared or self._read(job)
        budget = cpu_budget(cost.cpu_seconds, self.settings)
        executor = _StoppableExecutor(self.executor, stop, budget)
        records = run_job(job.kind, options, executor, stored)
        try:
            for record in records:
                try:
                    text = json.dumps(record, allow_nan=False)
                except ValueError:  # a NaN or an infinity somewhere: null in JSON
                    record = finite_json(record)
                    text = json.dumps(record)
                with self._lock:
                    if stop.is_set():
                        return
                    produced += 1
                    sequence = self.store.append(job.id, record, done=produced, text=text)
                self.hub.publish(job.id, Published(sequence, text))
        finally:
            close = getattr(records, "close", None)
            if close is not None:  # now, not when collected: the workers stop (a store error)
                close()
