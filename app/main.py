"""The app factory: ``create_app(settings)`` builds the FastAPI application; errors of the core
are mapped to HTTP statuses here, in one place."""

from __future__ import annotations

from fastapi import FastAPI, Request
from fastapi.middleware.cors import CORSMiddleware
from fastapi.responses import JSONResponse

import bogie
from app.api import presets
from app.settings import Settings, load_settings
from bogie.errors import BogieError, ConvergenceError, PresetNotFoundError

API_PREFIX = "/api/v1"


def create_app(settings: Settings | None = None) -> FastAPI:
    """The service, configured by ``settings`` (default: from the environment)."""
    settings = settings or load_settings()
    app = FastAPI(
        title="bogie-lab",
        version=bogie.__version__,
        description="Nonlinear lateral dynamics of railway bogies: jobs and results.",
    )
    app.state.settings = settings
    if settings.cors_origins:
        app.add_middleware(CORSMiddleware, allow_origins=settings.cors_origins,
                           allow_methods=["*"], allow_headers=["*"])  # fmt: skip

    @app.exception_handler(BogieError)
    async def bogie_error(request: Request, exc: BogieError) -> JSONResponse:
        status = 404 if isinstance(exc, PresetNotFoundError) else (
            500 if isinstance(exc, ConvergenceError) else 422)  # fmt: skip
        return JSONResponse(status_code=status, content={"detail": str(exc)})

    @app.get(f"{API_PREFIX}/health", tags=["service"], summary="Liveness and version")
    def health() -> dict[str, str]:
        return {"status": "ok", "version": bogie.__version__}

    app.include_router(presets.router, prefix=API_PREFIX)
    return app
