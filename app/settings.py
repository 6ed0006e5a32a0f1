"""The service's settings: one validated object, read from ``BOGIE_*`` environment variables by
a function (not at import), so that tests build their own."""

from __future__ import annotations

import os
from pathlib import Path

from pydantic import Field, field_validator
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
    dask_scheduler: str | None = Field(
        None,
        description="address of a Dask scheduler (tcp://host:8786): jobs run on that "
        "cluster instead of local worker processes (needs the dask extra)",
    )
    worker_niceness: int = Field(
        10, ge=0, le=19, description="scheduling niceness of the workers (the API stays quick)"
    )
    max_running_jobs: int = Field(2, ge=1, le=256, description="jobs run at the same time")
    max_queued_jobs: int = Field(200, ge=1, description="jobs waiting before submissions get 503")
    max_speeds: int = Field(20_000, ge=1, le=100_000, description="speeds of one sweep")
    max_points: int = Field(2_000, ge=2, description="points of one continuation")
    max_samples: int = Field(5_000_000, ge=1_000, description="sampled values of one analysis")
    max_simulated_seconds: float = Field(
        250_000.0, gt=0, description="integrated time of one job [s] (all speeds together)"
    )
    resume_interrupted: bool = Field(
        True, description="on start, resume jobs a stopped server left running"
    )
    max_resume_attempts: int = Field(
        3, ge=1, le=100, description="starts of a job a crashed server left running before it "
        "is failed instead of resumed again (a job that kills its server would loop)")  # fmt: skip

    @field_validator("token", "dask_scheduler", mode="before")
    @classmethod
    def _empty_is_unset(cls, value: object) -> object:
        return None if value == "" else value  # BOGIE_TOKEN= (as compose passes it): no token


def load_settings(**overrides: object) -> Settings:
    """Settings from the environment, with ``overrides`` taking precedence."""
    return Settings(**overrides)  # type: ignore[arg-type]
