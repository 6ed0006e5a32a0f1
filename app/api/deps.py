"""Dependencies of the routes, as ``Annotated`` aliases: the jobs service and the token checks.

With ``settings.token`` set, mutating endpoints need ``Authorization: Bearer <token>`` (401
without it, 403 with a wrong one); reads need it too unless ``settings.open_reads``.
"""

from __future__ import annotations

import secrets
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from app.jobs.service import JobService
from app.settings import Settings

_bearer = HTTPBearer(auto_error=False, description="the service token (BOGIE_TOKEN)")


def _service(request: Request) -> JobService:
    return request.app.state.jobs


def _settings(request: Request) -> Settings:
    return request.app.state.settings


def _check(settings: Settings, credentials: HTTPAuthorizationCredentials | None) -> None:
    if settings.token is None:
        return
    if credentials is None:
        raise HTTPException(401, "this endpoint needs a bearer token",
                            headers={"WWW-Authenticate": "Bearer"})  # fmt: skip
    if not secrets.compare_digest(credentials.credentials.encode(), settings.token.encode()):
        raise HTTPException(403, "the bearer token is not valid")


def _require_write(
    request: Request, credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)]
) -> None:
    _check(_settings(request), credentials)


def _require_read(
    request: Request, credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)]
) -> None:
    settings = _settings(request)
    if not settings.open_reads:
        _check(settings, credentials)


Jobs = Annotated[JobService, Depends(_service)]
CurrentSettings = Annotated[Settings, Depends(_settings)]
CanWrite = Depends(_require_write)
CanRead = Depends(_require_read)
