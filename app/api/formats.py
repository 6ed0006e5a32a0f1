"""The served formats in the OpenAPI schema: a job's result (``/jobs/{id}/result``, its study's
document with the ``job`` entry the service adds) and its events (``/jobs/{id}/events``: one
``record`` event per record of its study, then one ``end`` event), from the models each study
declares (``Study.record_model``, ``Study.document_model``), so that the schema and what the
core writes cannot part: tests/test_studies.py validates every study's served result and
records against it."""

from __future__ import annotations

from typing import Any, Literal, Union

from pydantic import BaseModel, ConfigDict, TypeAdapter, create_model

from app.jobs.results import JobHeader
from app.jobs.service import EndEvent
from bogie.studies import registry

RESULT_PATH = "/api/v1/jobs/{job_id}/result"
EVENTS_PATH = "/api/v1/jobs/{job_id}/events"
REF = "#/components/schemas/{model}"


def served_results() -> Any:
    """The body of a JSON result: one of the studies' documents with its ``job`` entry, or,
    for a study whose one record is its document, the format alone while it has none."""
    documents = {s.document_model for s in registry.studies().values() if s.document_model}
    served = [
        create_model(f"{model.__name__}Result", __base__=model, job=(JobHeader, ...))
        for model in sorted(documents, key=lambda m: m.__name__)
    ]
    formats = sorted({s.format for s in registry.studies().values() if s.format})
    pending = create_model(
        "PendingResult",
        __base__=BaseModel,
        __config__=ConfigDict(extra="forbid"),
        format=(Literal[tuple(formats)], ...),  # type: ignore[arg-type]
        job=(JobHeader, ...),
    )
    return Union[(*served, pending)]


def add_formats(schema: dict[str, Any]) -> dict[str, Any]:
    """``schema`` (the app's OpenAPI) with the served formats in its components, the result's
    JSON body and the events' payloads (``x-events``: the schema of each event's data)."""
    components = schema.setdefault("components", {}).setdefault("schemas", {})

    def named(annotation: Any, name: str | None = None) -> dict[str, str]:
        """A reference to the schema of ``annotation`` (a model: under its name), which it
        and the schemas it uses join the components under."""
        found = TypeAdapter(annotation).json_schema(ref_template=REF)
        name = name or annotation.__name__
        for key, definition in [*found.pop("$defs", {}).items(), (name, found)]:
            if components.setdefault(key, definition) != definition:
                raise ValueError(f"two schemas named {key} in the OpenAPI components")
        return {"$ref": REF.format(model=name)}

    result = schema["paths"][RESULT_PATH]["get"]["responses"]["200"]["content"]
    result["application/json"] = {"schema": named(served_results(), "JobResult")}
    records = {
        name: named(
            study.record_model,
            None if isinstance(study.record_model, type) else f"{name.capitalize()}Records",
        )
        for name, study in registry.studies().items()
        if study.record_model is not None
    }
    events = schema["paths"][EVENTS_PATH]["get"]
    events["x-events"] = {
        "record": {"description": "by the job's kind", "schemas": records},
        "end": named(EndEvent),
    }
    return schema
