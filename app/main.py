"""The app factory: ``create_app(settings)`` builds the FastAPI application; errors of the core
and of the jobs service are mapped to HTTP statuses here, in one place.

The jobs service (store, worker pool, job threads) starts and stops with the application's
lifespan. Tests pass their own store or executor (an in-memory store, a serial executor).
"""

from __future__ import annotations

import asyncio
import gc
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any, Literal

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.middleware.cors import CORSMiddleware
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import HTMLResponse, JSONResponse
from uvicorn.middleware.proxy_headers import ProxyHeadersMiddleware

import bogie
from app.api import dashboard, jobs, presets, studies
from app.api.deps import StreamSlots
from app.api.errors import EVERY_ROUTE, ErrorPublic, error_responses, field_errors
from app.api.formats import add_formats
from app.api.limits import (
    AnonymousLimit,
    BodySizeLimit,
    HostCheck,
    PerMinute,
    SecurityHeaders,
    printable,
)
from app.jobs.lifecycle import InvalidTransition
from app.jobs.pool import warmed_pool
from app.jobs.presets import PresetCatalog, ReadOnlyPreset
from app.jobs.results import RenderedResults
from app.jobs.service import (
    STORE_RETRY_AFTER_S,
    JobService,
    ServiceBusy,
    store_trouble,
)
from app.jobs.store import (
    JobStore,
    PresetExists,
    SQLiteJobStore,
    StoreError,
    StoreFull,
    UnknownJob,
    UnknownPreset,
)
from app.settings import Settings, load_settings
from bogie.dynamics.executors import Executor
from bogie.errors import BogieError, ConvergenceError, PresetNotFoundError

API_PREFIX = "/api/v1"


class Unhealthy(ErrorPublic):
    """The health check's 503: why, and the version (neither when the connection limit, not
    the check, answered)."""

    status: Literal["unavailable"] | None = None
    version: str | None = None


def _invalid_body(message: str, kind: str) -> JSONResponse:
    """A 422 of the request body as a whole, in the form of the others (one field error)."""
    error = {"loc": ["body"], "msg": message, "type": kind}
    return JSONResponse(status_code=422, content={"detail": field_errors([error])})


def _executor(settings: Settings, given: Executor | None) -> tuple[Executor, Any]:
    """The executor jobs run on, and the Dask client to close (if any)."""
    if given is not None:
        return given, None
    if settings.dask_scheduler:
        from distributed import Client

        from bogie.dynamics.dask_executor import DaskExecutor

        client = Client(settings.dask_scheduler)
        return DaskExecutor(client), client
    return warmed_pool(settings.workers, settings.worker_niceness), None  # jobs wait for it


def create_app(
    settings: Settings | None = None,
    *,
    store: JobStore | None = None,
    executor: Executor | None = None,
) -> FastAPI:
    """The service, configured by ``settings`` (default: from the environment), on ``store``
    (default: the SQLite file of the settings) and ``executor`` (default: the Dask cluster at
    ``settings.dask_scheduler`` if set, else a pool of ``settings.workers`` processes)."""
    settings = settings or load_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        pool, cluster = _executor(settings, executor)
        service = JobService(store or SQLiteJobStore(settings.database), pool, settings)
        service.start()
        app.state.jobs = service
        # (Made here, on the loop that serves: an asyncio semaphore belongs to one loop.)
        app.state.store_reads = asyncio.Semaphore(jobs.CONCURRENT_READS)
        app.state.result_builds = asyncio.Semaphore(jobs.CONCURRENT_BUILDS)
        app.state.presets = PresetCatalog(service.store)
        # The imported science is hundreds of thousands of long-lived objects: keep them out
        # of the collector's full passes, each a pause of the event loop.
        gc.collect()
        gc.freeze()
        try:
            yield
        finally:
            service.stop()
            if executor is None:
                pool.close()
            if cluster is not None:
                cluster.close()

    app = FastAPI(
        title="bogie-lab",
        version=bogie.__version__,
        description="Nonlinear lateral dynamics of railway bogies: jobs and results.",
        lifespan=lifespan,
        docs_url=None,  # served below from the installed swagger-ui, not a CDN
        responses=error_responses(*EVERY_ROUTE),
    )
    app.state.settings = settings
    app.state.auth_failures = PerMinute()
    app.state.submissions = PerMinute()
    app.state.results = RenderedResults(settings.result_cache_bytes)
    app.state.streams = StreamSlots(settings.max_streams, settings.max_streams_per_job)
    app.add_middleware(BodySizeLimit, max_bytes=settings.max_body_bytes)
    app.add_middleware(
        AnonymousLimit, token=settings.token, per_minute=settings.anonymous_requests_per_minute
    )
    app.add_middleware(SecurityHeaders)
    app.add_middleware(HostCheck, allowed=settings.allowed_hosts)
    if settings.cors_origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["*"],
            allow_headers=["*"],
        )
    if settings.trusted_proxies:  # (outermost: every limit and log line sees the client)
        app.add_middleware(ProxyHeadersMiddleware, trusted_hosts=settings.trusted_proxies)

    @app.exception_handler(RequestValidationError)
    async def invalid_request(request: Request, exc: RequestValidationError) -> JSONResponse:
        # (Not FastAPI's own handler: it echoes each error's input, the whole body for a
        # missing field, and fails on a NaN or a lone surrogate among them.)
        return JSONResponse(status_code=422, content={"detail": field_errors(exc.errors())})

    @app.exception_handler(UnicodeEncodeError)
    async def not_unicode(request: Request, exc: UnicodeEncodeError) -> JSONResponse:
        # pydantic raises this, not a validation error, where a field that parses text (a
        # number given as a string) meets a lone surrogate: only a request can bring one.
        if exc.reason != "surrogates not allowed":
            raise exc
        return _invalid_body(
            "text with a lone surrogate (\\ud800-\\udfff) is not Unicode", "string_unicode"
        )

    @app.exception_handler(BogieError)
    async def bogie_error(request: Request, exc: BogieError) -> JSONResponse:
        if isinstance(exc, PresetNotFoundError | ConvergenceError):
            status = 404 if isinstance(exc, PresetNotFoundError) else 500
            return JSONResponse(status_code=status, content={"detail": printable(str(exc))})
        # The core's input errors are a 422 like the others: the request, as one bad field.
        return _invalid_body(str(exc), "value_error")

    @app.get("/docs", include_in_schema=False)
    def api_docs() -> HTMLResponse:
        return get_swagger_ui_html(
            openapi_url="/openapi.json",
            title="bogie-lab API",
            swagger_js_url="/vendor/swagger-ui/swagger-ui-bundle.js",
            swagger_css_url="/vendor/swagger-ui/swagger-ui.css",
            swagger_favicon_url="data:,",
        )

    @app.exception_handler(UnknownJob)
    async def unknown_job(request: Request, exc: UnknownJob) -> JSONResponse:
        return JSONResponse(status_code=404, content={"detail": f"no job {exc.args[0]}"})

    @app.exception_handler(UnknownPreset)
    async def unknown_preset(request: Request, exc: UnknownPreset) -> JSONResponse:
        detail = f"no preset {exc.args[0]!r}; GET /api/v1/presets lists them"
        return JSONResponse(status_code=404, content={"detail": printable(detail)})

    @app.exception_handler(PresetExists)
    async def preset_exists(request: Request, exc: PresetExists) -> JSONResponse:
        return JSONResponse(status_code=409, content={"detail": printable(str(exc))})

    @app.exception_handler(ReadOnlyPreset)
    async def read_only_preset(request: Request, exc: ReadOnlyPreset) -> JSONResponse:
        return JSONResponse(status_code=403, content={"detail": printable(str(exc))})

    @app.exception_handler(InvalidTransition)
    async def invalid_transition(request: Request, exc: InvalidTransition) -> JSONResponse:
        return JSONResponse(status_code=409, content={"detail": str(exc)})

    @app.exception_handler(ServiceBusy)
    async def busy(request: Request, exc: ServiceBusy) -> JSONResponse:
        return JSONResponse(
            status_code=503, content={"detail": str(exc)}, headers={"Retry-After": "30"}
        )

    @app.exception_handler(StoreFull)
    async def store_full(request: Request, exc: StoreFull) -> JSONResponse:
        detail = "the server's job store is full; delete finished jobs or try again later"
        return JSONResponse(status_code=507, content={"detail": detail})

    @app.exception_handler(StoreError)
    async def store_unavailable(request: Request, exc: StoreError) -> JSONResponse:
        # (A full store keeps its 507 above.) As the health check says it, with no path.
        return JSONResponse(
            status_code=503,
            content={"detail": printable(store_trouble(exc))},
            headers={"Retry-After": str(STORE_RETRY_AFTER_S)},
        )

    unhealthy: dict[int | str, dict[str, Any]] = {
        503: {"model": Unhealthy, "description": "the job store cannot be written"}
    }

    @app.get(
        f"{API_PREFIX}/health",
        tags=["service"],
        responses=unhealthy,
        summary="Health: the job store takes a write",
    )
    def health(request: Request) -> Any:
        """200 ``{"status": "ok", ...}`` while the store takes a write, 503 when it does not.
        ``kernels`` (with the worker pool): ``{"state": "warming" or "ready", "done",
        "total", "seconds"}``, the numba kernels compiled or loaded on the workers at start
        (ready: the integrator's, which jobs wait for; done of total: every group); while
        they warm up the service is healthy and takes jobs, which wait queued."""
        jobs: JobService | None = getattr(request.app.state, "jobs", None)
        problem = "the service is starting" if jobs is None else jobs.store_problem()
        if problem is not None:
            return JSONResponse(
                status_code=503,
                content={
                    "status": "unavailable",
                    "detail": printable(problem),
                    "version": bogie.__version__,
                },
                headers={"Retry-After": str(STORE_RETRY_AFTER_S)},
            )
        kernels = jobs.kernels() if jobs is not None else None
        return {
            "status": "ok",
            "version": bogie.__version__,
            **({"kernels": kernels} if kernels is not None else {}),
        }

    app.include_router(presets.router, prefix=API_PREFIX)
    app.include_router(studies.router, prefix=API_PREFIX)

    # A job may name a user preset: its values go into the request as it is read (app.jobs.presets).
    def resolve_presets(params: Any) -> Any:
        return app.state.presets.resolve(params)

    app.include_router(jobs.submission_router(resolve_presets), prefix=API_PREFIX)
    app.include_router(jobs.router, prefix=API_PREFIX)
    dashboard.mount(app)
    openapi = app.openapi

    def with_formats() -> dict[str, Any]:
        if app.openapi_schema is None:
            app.openapi_schema = add_formats(openapi())
        return app.openapi_schema

    app.openapi = with_formats  # type: ignore[method-assign]
    return app
