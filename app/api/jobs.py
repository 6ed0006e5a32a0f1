"""``/jobs``: submit, list, inspect, cancel, delete and resume jobs; stream their records as
Server-Sent Events; fetch their results as JSON or CSV."""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator, Callable
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Body, Header, HTTPException, Path, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError
from fastapi.responses import StreamingResponse
from pydantic import BaseModel
from starlette.background import BackgroundTask

from app.api.deps import (
    TICKET_SECONDS,
    CanRead,
    CanStream,
    CanWrite,
    CurrentSettings,
    Jobs,
    StreamSlots,
    count_submission,
    make_ticket,
)
from app.api.errors import ONE_JOB, READ, WRITE, error_responses
from app.jobs.lifecycle import JobStatus
from app.jobs.results import (
    Format,
    Page,
    Parts,
    RenderedResults,
    frame,
    listed_entries,
    page_reader,
    parts,
    render,
    written_by_record,
)
from app.jobs.service import JobService, end_event
from app.jobs.specs import job_create, kinds, limit_errors, options_of, parse_spec
from app.jobs.store import Job, UnknownJob
from bogie.errors import BogieError

router = APIRouter(prefix="/jobs", tags=["jobs"])
JobId = Annotated[str, Path(pattern="^[0-9a-f]{32}$", description="the job's id")]
KEEPALIVE_S = 15.0  # a comment line this often keeps proxies from closing an idle stream
# Live records are sent at most this often per stream, in one write: with many listeners of a
# fast sweep that is one write where there were dozens (a plot does not see 50 ms).
COALESCE_S = 0.05
# A write does not give the event loop back (the socket takes it or the transport buffers it):
# bursts (a finished chunk of a sweep, a reconnect's backlog) go out in parts, with a turn for
# the other tasks between them.
EVENTS_PER_WRITE = 50
# A reconnecting stream reads the records it missed from the store a page at a time: the
# memory of a stream is one page, not the job's whole result.
RECORDS_PER_READ = 500
# Pages are read in the thread pool, at most this many at once: each holds the GIL while it
# builds its rows, and forty of them (the pool's size) would keep the event loop, which
# answers every other request, waiting its turn for the GIL behind them.
CONCURRENT_READS = 2
# A result is assembled from all its job's records at once, or its frame built from all of
# them (written by record): one at a time (the memory of one job's records); a request for
# the same finished job waiting meanwhile then finds it made.
CONCURRENT_BUILDS = 1
# A result written by record reads this many records a page (a sweep's record can be 50 kB).
RESULT_RECORDS_PER_READ = 50
SEEN_STATUS = (
    "the status the caller saw: the delete is done only while the job has it (409 "
    "otherwise, and nothing is done)"
)
ENDED = (*(s for s in JobStatus if s.finished), JobStatus.INTERRUPTED)


class Progress(BaseModel):
    done: int  # units done: speeds (sweep), continuation steps, analyses
    total: int
    fraction: float


class JobPublic(BaseModel):
    id: str
    kind: str
    status: JobStatus
    spec: dict[str, Any]
    progress: Progress
    records: int  # records stored: the last event id
    created: float  # Unix time [s]
    started: float | None
    finished: float | None
    elapsed: float | None  # running time so far or in all [s]
    error: str | None
    links: dict[str, str]

    @classmethod
    def of(cls, job: Job, now: float | None = None) -> JobPublic:
        end = job.finished if job.finished is not None else now
        base = f"/api/v1/jobs/{job.id}"
        # A continuation's total counts the points its branches may have (its branch records
        # come on top, and its branches may end sooner): an upper bound.
        done = min(job.done, job.total)
        return cls(
            id=job.id,
            kind=job.kind,
            status=job.status,
            spec=job.spec,
            progress=Progress(
                done=done, total=job.total, fraction=done / job.total if job.total else 0.0
            ),
            records=job.records,
            created=job.created,
            started=job.started,
            finished=job.finished,
            elapsed=(end - job.started) if job.started is not None and end else None,
            error=job.error,
            links={"self": base, "events": f"{base}/events", "result": f"{base}/result"},
        )


class JobsPublic(BaseModel):
    jobs: list[JobPublic]
    limit: int
    offset: int
    next_offset: int | None  # the next page, if there may be one


def submission_router(resolve_presets: Callable[[Any], Any] | None = None) -> APIRouter:
    """Submitting and listing jobs: their body and query derive from the registered studies,
    so this router is made when the app is (a study registered before appears in it).
    ``resolve_presets`` turns a job's ``params`` naming a user preset into its values."""
    studies = APIRouter(prefix="/jobs", tags=["jobs"])
    body = job_create(resolve_presets)  # the union of the studies' request models

    def submit(request: Request, jobs: Jobs, settings: CurrentSettings, spec: Any) -> JobPublic:
        count_submission(request)
        options = options_of(spec)  # (what the job's run takes: its cost and path with it)
        cost = jobs.cost(spec.kind, options)
        errors = limit_errors(options, cost, settings)
        if errors:
            raise RequestValidationError(errors)
        return JobPublic.of(jobs.submit(spec.kind, options, cost))

    # The body's type is made here, not in this module's namespace (where the string
    # annotations are looked up).
    submit.__annotations__["spec"] = Annotated[body, Body(discriminator="kind")]
    studies.post(
        "",
        status_code=201,
        dependencies=[CanWrite],
        summary="Submit a job",
        responses=error_responses(*WRITE, 422),
    )(submit)

    @studies.get(
        "",
        dependencies=[CanRead],
        summary="Jobs, newest first",
        responses=error_responses(*READ, 422),
    )
    def list_jobs(
        jobs: Jobs,
        status: JobStatus | None = None,
        kind: Annotated[Literal[kinds()] | None, Query()] = None,  # type: ignore[valid-type]
        limit: Annotated[int, Query(ge=1, le=500)] = 50,
        offset: Annotated[int, Query(ge=0, le=10**9)] = 0,
    ) -> JobsPublic:
        found = jobs.list_jobs(status, kind, limit, offset)
        now = time.time()
        return JobsPublic(
            jobs=[JobPublic.of(j, now) for j in found],
            limit=limit,
            offset=offset,
            next_offset=offset + limit if len(found) == limit else None,
        )

    return studies


@router.get(
    "/{job_id}",
    dependencies=[CanRead],
    summary="A job: status, progress, timings",
    responses=error_responses(*READ, *ONE_JOB),
)
async def get_job(jobs: Jobs, job_id: JobId) -> JobPublic:
    # One primary-key read (WAL: never waits for the writers), done on the event loop: a trip
    # through the thread pool costs more than the read (tests/app/test_load.py: p99 15 ms
    # this way, 17 ms through the pool).
    return JobPublic.of(jobs.get(job_id), time.time())


@router.delete(
    "/{job_id}",
    dependencies=[CanWrite],
    summary="Cancel an unfinished job (200), or delete a finished one with its data (204: "
    "only with ?status=, the status the caller saw; 409 without it)",
    responses={204: {"description": "deleted"}, **error_responses(*WRITE, *ONE_JOB, 409)},
)
def delete_job(
    request: Request,
    jobs: Jobs,
    job_id: JobId,
    status: Annotated[JobStatus | None, Query(description=SEEN_STATUS)] = None,
) -> Any:
    cancelled = jobs.delete(job_id, status)
    if cancelled is None:
        request.app.state.results.forget(job_id)
        return Response(status_code=204)
    return JobPublic.of(cancelled, time.time())


@router.post(
    "/{job_id}/cancel",
    dependencies=[CanWrite],
    summary="Cancel an unfinished job (409 for a finished one, which is kept)",
    responses=error_responses(*WRITE, *ONE_JOB, 409),
)
def cancel_job(jobs: Jobs, job_id: JobId) -> JobPublic:
    return JobPublic.of(jobs.cancel(job_id), time.time())


@router.post(
    "/{job_id}/resume",
    dependencies=[CanWrite],
    summary="Resume an interrupted job",
    responses=error_responses(*WRITE, *ONE_JOB, 409),
)
def resume_job(jobs: Jobs, job_id: JobId) -> JobPublic:
    return JobPublic.of(jobs.resume(job_id), time.time())


@router.get(
    "/{job_id}/result",
    dependencies=[CanRead],
    summary="The result so far: JSON (the core's document) or CSV of the points",
    response_class=StreamingResponse,
    responses={
        200: {"content": {"application/json": {}, "text/csv": {}}},
        **error_responses(*READ, *ONE_JOB, 409),
    },
)
async def get_result(
    request: Request, jobs: Jobs, job_id: JobId, format: Literal["json", "csv"] = "json"
) -> StreamingResponse:
    job = jobs.get(job_id)
    try:
        parse_spec(job.spec)
    except (KeyError, ValueError, BogieError) as exc:  # a row the store could not read
        raise HTTPException(
            409, f"this job's stored request cannot be read ({job.error or exc})"
        ) from None
    rendered: RenderedResults = request.app.state.results
    key = rendered.key(job, format)
    body = rendered.get(key)
    headers = {}
    if format == "csv":
        headers["Content-Disposition"] = f'attachment; filename="{job.kind}-{job.id}.csv"'
    media_type = "text/csv; charset=utf-8" if format == "csv" else "application/json"
    if body is None and written_by_record(job, format):
        read = page_reader(jobs.record_texts_after, job, RESULT_RECORDS_PER_READ)
        async with request.app.state.result_builds:  # (the frame reads every record)
            head, tail = await run_in_threadpool(frame, job, read)
        # Written as it is read, the build's turn given back: a slow reader holds no one up.
        keep = (lambda body: rendered.put(key, body)) if key is not None else None
        written = _by_record(job, read, head, tail, request.app.state.store_reads)
        return StreamingResponse(
            _in_parts(written, keep, rendered.max_bytes), media_type=media_type, headers=headers
        )
    if body is None:
        async with request.app.state.result_builds:
            body = rendered.get(key)  # (a request before this one may have made it)
            if body is None:
                body = await run_in_threadpool(_render, jobs, job, format)
                rendered.put(key, body)
    headers["Content-Length"] = str(len(body))
    return StreamingResponse(_parts(body), media_type=media_type, headers=headers)


def _render(jobs: JobService, job: Job, format: Format) -> bytes:
    return render(job, [record for _, record in jobs.records_after(job.id, 0)], format)


async def _parts(body: bytes) -> AsyncIterator[bytes]:
    for part in parts(body):  # a large result in parts, the other requests served between
        yield part
        await asyncio.sleep(0)


async def _by_record(
    job: Job, read: Page, head: bytes, tail: bytes, reads: asyncio.Semaphore
) -> AsyncIterator[bytes]:
    """The document: its frame's head, its listed records a page at a time (read under
    ``reads``, the app's), its frame's tail."""
    yield head
    after, first, options = 0, True, parse_spec(job.spec)
    while after < job.records:
        async with reads:
            after, records = await run_in_threadpool(read, after)
        entries = await run_in_threadpool(listed_entries, job, options, records)
        if entries:
            yield (b"" if first else b",") + b",".join(entries)
            first = False
    yield tail


async def _in_parts(
    written: AsyncIterator[bytes], keep: Callable[[bytes], None] | None, max_bytes: int
) -> AsyncIterator[bytes]:
    """What is written, in parts of PART_BYTES, the other requests served between; the whole
    body given to ``keep`` at its end if it is at most ``max_bytes``. A result whose records
    went meanwhile ends the response unfinished (never a document that claims to be whole)."""
    buffer, kept = Parts(), bytearray() if keep is not None else None
    async for data in written:
        for part in buffer.add(data):
            yield part
            await asyncio.sleep(0)
        if kept is not None:
            kept += data
            if len(kept) > max_bytes:
                kept = None
    for part in buffer.rest():
        yield part
    if keep is not None and kept is not None:
        keep(bytes(kept))


@router.post(
    "/{job_id}/ticket",
    dependencies=[CanRead],
    summary="A short-lived ticket for this job's event stream (an EventSource sends no header)",
    responses=error_responses(*READ, *ONE_JOB),
)
def stream_ticket(jobs: Jobs, settings: CurrentSettings, job_id: JobId) -> dict[str, Any]:
    jobs.get(job_id)  # 404 for an unknown job
    return {"ticket": make_ticket(settings, job_id), "expires_in": TICKET_SECONDS}


@router.get(
    "/{job_id}/events",
    dependencies=[CanStream],
    summary="Server-Sent Events: one per record (id = record number), then an end event",
    response_class=StreamingResponse,
    responses={200: {"content": {"text/event-stream": {}}}, **error_responses(*READ, *ONE_JOB)},
)
async def stream_events(
    request: Request,
    jobs: Jobs,
    job_id: JobId,
    last_event_id: Annotated[int | None, Header(ge=0, le=2**62)] = None,
    after: Annotated[int | None, Query(ge=0, le=2**62, description="as Last-Event-ID")] = None,
) -> StreamingResponse:
    jobs.get(job_id)  # 404 before the stream starts (a quick read: see get_job)
    start = last_event_id if last_event_id is not None else (after or 0)
    slots: StreamSlots = request.app.state.streams
    give_back = slots.take(job_id)  # 503 when too many are open
    return StreamingResponse(
        _giving_back(_events(jobs, job_id, start, request.app.state.store_reads), give_back),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"},
        background=BackgroundTask(give_back),  # (also if the stream never started)
    )


async def _giving_back(events: AsyncIterator[str], give_back: Any) -> AsyncIterator[str]:
    """The events; the stream's slot given back as soon as they end or the client leaves."""
    try:
        async for event in events:
            yield event
    finally:
        give_back()


def _record_event(sequence: int, data: str) -> str:
    return f"id: {sequence}\nevent: record\ndata: {data}\n\n"


def _end_event(data: str) -> str:
    return f"event: end\ndata: {data}\n\n"


async def _events(
    jobs: JobService, job_id: str, last: int, reads: asyncio.Semaphore
) -> AsyncIterator[str]:
    """Records after ``last`` from the store, then live ones from the hub (the store again
    after any gap), until the job ends. Events waiting together go out in one write. Pages
    are read under ``reads`` (the app's)."""
    with jobs.hub.subscribe(job_id) as inbox:
        while True:
            try:
                job = jobs.get(job_id)  # before the records: all it had stored are read below
                while True:
                    async with reads:
                        page = await run_in_threadpool(
                            jobs.record_texts_after, job_id, last, RECORDS_PER_READ
                        )
                    for start in range(0, len(page), EVENTS_PER_WRITE):
                        part = page[start : start + EVENTS_PER_WRITE]
                        yield "".join(_record_event(sequence, text) for sequence, text in part)
                        last = part[-1][0]
                        await asyncio.sleep(0)  # the other streams and requests get their turn
                    if len(page) < RECORDS_PER_READ:
                        break
            except UnknownJob:
                yield _end_event(end_event(None))
                return
            if job.status in ENDED:
                yield _end_event(end_event(job))
                return
            in_order = True
            while in_order:  # live records, as long as they come in order
                try:
                    waiting = [await asyncio.wait_for(inbox.get(), KEEPALIVE_S)]
                except TimeoutError:
                    yield ": keepalive\n\n"
                    break  # and look at the store: the job may have ended meanwhile
                await asyncio.sleep(COALESCE_S)  # let a burst gather: one write, not hundreds
                while not inbox.empty():
                    waiting.append(inbox.get_nowait())
                chunk: list[str] = []
                for published in waiting:
                    if published.end and published.sequence == last:
                        yield "".join(chunk) + _end_event(published.data)  # all were sent
                        return
                    if published.end or not 0 < published.sequence <= last + 1:
                        in_order = False  # the end, a gap, an overflow: the store has the rest
                        break
                    if published.sequence == last + 1:  # (not one read from the store before)
                        chunk.append(_record_event(published.sequence, published.data))
                        last = published.sequence
                    if len(chunk) == EVENTS_PER_WRITE:
                        yield "".join(chunk)
                        chunk = []
                        await asyncio.sleep(0)
                if chunk:
                    yield "".join(chunk)
