"""A job's full result, assembled from its stored records by its study: the study's versioned
JSON document (the same the CLI writes) with a ``job`` entry, and its CSV. A running job's
result holds the records so far."""

from __future__ import annotations

from typing import Any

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
