"""The served formats: each study's records and document as pydantic models, exact (a key the
core does not write, or one it always writes left out, is refused), in the service's OpenAPI
schema for the result and the events of every study. That the core writes what the models say
is checked on every study's real run, as the service serves it (tests/test_studies.py)."""

from __future__ import annotations

import json
from typing import Any, get_args

import jsonschema
import pytest
from pydantic import TypeAdapter, ValidationError

from app.api.formats import EVENTS_PATH, RESULT_PATH, served_results
from app.jobs.lifecycle import JobStatus
from app.jobs.service import EndEvent, end_event
from app.jobs.store import Job
from app.main import create_app
from app.settings import load_settings
from bogie.dynamics.executors import SerialExecutor
from bogie.studies import registry

SWEEP = {"v_start": 90.0, "v_end": 90.5, "dv": 0.5, "transient": 0.5, "record": 0.5}


@pytest.fixture(scope="module")
def sweep_document() -> dict[str, Any]:
    study = registry.get("sweep")
    options = study.parse(SWEEP)
    return json.loads(json.dumps(study.document(options, list(study.run(options)))))


def test_a_record_is_refused_with_a_key_the_core_does_not_write_or_without_one_it_does(
    sweep_document: dict[str, Any],
) -> None:
    model = registry.get("sweep").record_model
    record = sweep_document["records"][0]
    model.model_validate(record)
    with pytest.raises(ValidationError, match="extra"):
        model.model_validate({**record, "peaks": []})
    with pytest.raises(ValidationError, match="carried_state"):
        model.model_validate({k: v for k, v in record.items() if k != "carried_state"})
    with pytest.raises(ValidationError, match="kind"):  # a class the classifier has not
        model.model_validate(
            {**record, "classification": {**record["classification"], "kind": "x"}}
        )


def test_a_study_s_format_is_its_document_model_s() -> None:
    for study in registry.studies().values():
        if study.document_model is not None:
            field = study.document_model.model_fields["format"]
            assert field.annotation.__args__ == (study.format,)  # type: ignore[union-attr]


def test_the_openapi_schema_serves_each_study_s_result_and_events() -> None:
    app = create_app(load_settings(workers=1), executor=SerialExecutor())
    schema = app.openapi()
    components = schema["components"]["schemas"]
    served = schema["paths"][RESULT_PATH]["get"]["responses"]["200"]["content"]
    assert served["application/json"]["schema"] == {"$ref": "#/components/schemas/JobResult"}
    results = {ref["$ref"].rsplit("/", 1)[1] for ref in components["JobResult"]["anyOf"]}
    modelled = [s for s in registry.studies().values() if s.document_model is not None]
    assert {f"{s.document_model.__name__}Result" for s in modelled} | {"PendingResult"} == results
    events = schema["paths"][EVENTS_PATH]["get"]["x-events"]
    assert set(events["record"]["schemas"]) == {s.name for s in modelled}
    assert events["end"] == {"$ref": "#/components/schemas/EndEvent"}
    for reference in events["record"]["schemas"].values():
        assert reference["$ref"].rsplit("/", 1)[1] in components


def test_the_openapi_schema_of_a_result_takes_the_served_one_and_refuses_another(
    sweep_document: dict[str, Any],
) -> None:
    """As a client of the schema reads it: JSON Schema (2020-12, OpenAPI 3.1's)."""
    components = create_app(load_settings(workers=1), executor=SerialExecutor()).openapi()[
        "components"
    ]
    result = {"$ref": "#/components/schemas/JobResult", "components": components}
    validator = jsonschema.Draft202012Validator(result)
    job = {"id": "0" * 32, "kind": "sweep", "status": "succeeded", "complete": True, "records": 2}
    validator.validate({**sweep_document, "job": job})
    record = {**sweep_document["records"][0], "peaks": []}
    assert not validator.is_valid({**sweep_document, "records": [record], "job": job})


def test_a_result_is_its_document_and_its_job_or_while_it_has_none_its_format(
    sweep_document: dict[str, Any],
) -> None:
    result = TypeAdapter(served_results())
    job = {"id": "0" * 32, "kind": "sweep", "status": "running", "complete": False, "records": 2}
    result.validate_python({**sweep_document, "job": job})
    result.validate_python({"format": "bogie.simulation", "job": {**job, "records": 0}})
    with pytest.raises(ValidationError):
        result.validate_python(sweep_document)  # (no job entry)
    with pytest.raises(ValidationError):
        result.validate_python({"format": "bogie.unknown", "job": job})


def test_the_end_event_is_as_its_model_says() -> None:
    job = Job(
        id="0" * 32, kind="sweep", spec={}, status=JobStatus.FAILED, error="it broke", records=3
    )
    ended = EndEvent.model_validate_json(end_event(job))
    assert (ended.status, ended.records, ended.error) == (JobStatus.FAILED, 3, "it broke")
    assert EndEvent.model_validate_json(end_event(None)).status == "deleted"


def test_the_format_names_every_label_the_tree_gives_a_special_point() -> None:
    from bogie.studies import branches
    from bogie.studies.stationary.format import Label

    assert set(get_args(Label)) == {*branches._LETTERS.values(), "C", "D"}
