"""The service's settings: one validated object, read from ``BOGIE_*`` environment variables by
a function (not at import), so that tests build their own."""

from __future__ import annotations

import os
from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class Settings(BaseSettings):
    """Service settings; each also as an environment variable ``BOGIE_<NAME>``."""

    model_config = SettingsConfigDict(env_prefix="BOGIE_", extra="forbid", frozen=True)

    database: Path = Field(Path("data/bogie-lab.sqlite"), description="SQLite job store file")
    workers: int = Field(default_factory=lambda: os.cpu_count() or 1, ge=1, le=256,
                         description="worker processes")  # fmt: skip
    token: str | None = Field(None, description="bearer token for mutating endpoints")
    open_reads: bool = Field(True, description="reads need no token even when one is set")
    cors_origins: list[str] = Field(default_factory=list, description="allowed CORS origins")
    max_body_bytes: int = Field(1_000_000, ge=1_000, description="largest request body")


def load_settings(**overrides: object) -> Settings:
    """Settings from the environment, with ``overrides`` taking precedence."""
    return Settings(**overrides)  # type: ignore[arg-type]
