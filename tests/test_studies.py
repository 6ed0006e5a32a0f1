"""One declaration per study: every registered study is offered by the CLI, the API and the
page with the same options and defaults, and the CLI and the API write the same document and
CSV for the same request (bit for bit: no timings are in them). A study declared in one test
module (``tests.toy_study``) appears everywhere with nothing else touched."""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient
from pydantic import TypeAdapter

import tests.toy_study  # noqa: F401  (registers the study "damping")
from app.api.formats import served_results
from app.jobs.results import render
from app.jobs.store import InMemoryJobStore
from app.main import create_app
from app.settings import load_settings
from bogie.cli import build_parser, main
from bogie.dynamics.executors import SerialExecutor
from bogie.studies import registry
from bogie.studies.options import FORM
from tests.app.conftest import BASE_URL

# A cheap request of every study (a study registered without one fails the test below).
REQUESTS: dict[str, dict[str, Any]] = {
    "simulate": {"speed": 100.0, "t_end": 0.5, "sample_rate": 20.0},
    "sweep": {
        "v_start": 90.0,
        "v_end": 91.0,
        "dv": 0.5,
        "transient": 1.0,
        "record": 1.0,
        "direction": "both",
    },
    "analysis": {"speed": 95.0, "transient": 1.0, "record": 2.0, "sample_rate": 100.0},
    "lyapunov": {"speed": 95.0, "count": 2, "transient": 1.0, "duration": 2.0},
    "stationary": {"v_min": 60.0, "v_max": 100.0, "locus_step": 10.0},
    "continuation": {"max_points": 4, "locus_step": 25.0, "switch": "none"},
    "calibration": {
        "unknowns": [{"name": "kpy", "low": 1e6, "high": 1e7}],
        "targets": [{"quantity": "hopf_speed", "value": 82.6}],
    },
    "map": {"parameter": "k0", "start": 1.0e7, "stop": 2.0e7, "count": 2, "curves": ["hopf"]},
    "attractors": {"v_start": 80.0, "v_end": 85.0, "dv": 5.0, "starts": 3, "budget": 5.0},
    "basin": {"speed": 80.0, "resolution": 2, "budget": 5.0},
    "damping": {"speed": 80.0},
}


@pytest.fixture(scope="module")
def api() -> Iterator[TestClient]:
    app = create_app(load_settings(workers=1), store=InMemoryJobStore(), executor=SerialExecutor())
    with TestClient(app, base_url=BASE_URL) as client:
        yield client


def subcommand(name: str) -> argparse.ArgumentParser:
    commands = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return commands.choices[name]  # type: ignore[no-any-return]


def jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value))


def test_every_study_has_a_request_here() -> None:
    assert set(registry.studies()) == set(REQUESTS)


# The built-in studies as the CLI, the service and the docs list them.
ORDER = (
    "simulate",
    "sweep",
    "analysis",
    "lyapunov",
    "stationary",
    "continuation",
    "calibration",
    "map",
    "attractors",
    "basin",
)


def test_the_registry_lists_every_room_in_rank_order() -> None:
    """Each package of bogie/studies with a study.py is one built-in study, found by the
    registry and listed by its rank; the plugins' after them (here the toy study)."""
    import bogie.studies

    folder = Path(bogie.studies.__file__).parent
    rooms = {path.parent.name for path in folder.glob("*/study.py")}
    found = registry.studies()
    assert list(found) == [*ORDER, "damping"]
    assert {registry.room(study) for study in found.values()} == {*rooms, None}
    assert registry.room(found["damping"]) is None
    builtin = [study for study in found.values() if registry.room(study) is not None]
    assert [s.rank for s in builtin] == sorted({s.rank for s in builtin})  # (none shared)
    for study in builtin:
        declaration = importlib.import_module(f"bogie.studies.{registry.room(study)}.study")
        assert declaration.STUDY is study


@pytest.mark.parametrize("name", list(REQUESTS))
def test_the_cli_the_api_and_the_page_offer_the_same_options(name: str, api: TestClient) -> None:
    study = registry.get(name)
    fields = {k: v for k, v in study.options.model_fields.items() if k != "params"}
    defaults = {
        k: jsonable(v.get_default(call_default_factory=True))
        for k, v in fields.items()
        if not v.is_required()
    }
    # The CLI: a flag per option, and the model's defaults where none is given.
    dests = {a.dest for a in subcommand(study.cli_name)._actions}
    assert set(fields) <= dests
    required = {k: REQUESTS[name][k] for k, v in fields.items() if v.is_required()}
    path = Path(f"/tmp/bogie-request-{name}.json")
    path.write_text(json.dumps(required))
    args = build_parser().parse_args([study.cli_name, "--spec", str(path)])
    from bogie.cli import request

    parsed = request(study, args).model_dump(mode="json")
    assert {k: parsed[k] for k in defaults} == defaults
    # The API: the request model's fields and defaults in the OpenAPI schema.
    schemas = api.get("/openapi.json").json()["components"]["schemas"]
    title = "".join(part.title() for part in name.split("_"))
    properties = schemas[f"{title}JobCreate"]["properties"]
    assert set(properties) == {*fields, "kind", "params"}
    assert {k: properties[k].get("default") for k in defaults} == defaults  # (None: left out)
    # The page: the forms are built from GET /studies.
    described = next(s for s in api.get("/api/v1/studies").json()["studies"] if s["name"] == name)
    assert [o["name"] for o in described["options"]] == list(fields)
    assert {o["name"]: o["default"] for o in described["options"] if not o["required"]} == (
        defaults
    )


def finished(api: TestClient, body: dict[str, Any]) -> dict[str, Any]:
    response = api.post("/api/v1/jobs", json=body)
    assert response.status_code == 201, response.text
    job_id = response.json()["id"]
    deadline = time.monotonic() + 300
    while api.get(f"/api/v1/jobs/{job_id}").json()["status"] in ("queued", "running"):
        assert time.monotonic() < deadline
        time.sleep(0.05)
    return {"id": job_id, "status": api.get(f"/api/v1/jobs/{job_id}").json()["status"]}


@pytest.mark.parametrize("name", list(REQUESTS))
def test_the_cli_and_the_api_write_the_same_document(
    name: str, api: TestClient, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    study = registry.get(name)
    spec, out, csv = tmp_path / "request.json", tmp_path / "out.json", tmp_path / "out.csv"
    spec.write_text(json.dumps(REQUESTS[name]))
    arguments = [study.cli_name, "--spec", str(spec), "--out", str(out), "--quiet"]
    assert main([*arguments, "--csv", str(csv)] if study.csv else arguments) == 0
    job = finished(api, {"kind": name, **REQUESTS[name]})
    assert job["status"] == "succeeded"
    body = api.get(f"/api/v1/jobs/{job['id']}/result").content
    # Written record by record or assembled whole, byte for byte the document of its records.
    stored = api.app.state.jobs  # type: ignore[attr-defined]
    records = [r for _, r in stored.records_after(job["id"], 0)]
    assert body == render(stored.get(job["id"]), records, "json")
    result = json.loads(body)
    assert result.pop("job")["complete"] is True
    assert result == json.loads(out.read_text())
    if study.csv:
        text = api.get(f"/api/v1/jobs/{job['id']}/result", params={"format": "csv"}).text
        assert text == csv.read_bytes().decode()
    # And Python's one call.
    assert jsonable(study.compute(study.parse(REQUESTS[name]))) == result
    # Its format is the one its study declares (where one does: the reader's).
    assert study.format in (None, result["format"])
    if study.document_model is not None:  # and its models' (the OpenAPI schema's), exactly
        TypeAdapter(served_results()).validate_json(body)
        study.document_model.model_validate(result)
        for record in records:
            TypeAdapter(study.record_model).validate_python(record)


def test_every_built_in_format_has_one_reader() -> None:
    found = registry.studies()
    formats = {s.name: s.format for s in found.values() if s.name != "damping"}
    assert None not in formats.values(), formats
    assert formats["stationary"] == formats["continuation"] == "bogie.continuation"
    assert registry.readers()["bogie.sweep"] is registry.get("sweep").from_document
    assert registry.read({"format": "test.damping", "records": []}) == {
        "format": "test.damping",
        "records": [],
    }  # a format no study declares: the document
    other = dataclasses.replace(found["stationary"], name="copy", from_document=lambda d: d)
    with pytest.raises(ValueError, match="has another reader"):
        registry.register(other)
    assert "copy" not in registry.studies()


def test_a_study_declared_in_one_module_is_everywhere(
    api: TestClient, capsys: pytest.CaptureFixture[str]
) -> None:
    assert "damping" in subcommand("damping").prog
    assert "DampingJobCreate" in api.get("/openapi.json").json()["components"]["schemas"]
    assert "damping" in [s["name"] for s in api.get("/api/v1/studies").json()["studies"]]
    # What it computes: the reference bogie is stable below its Hopf point (84.93 m/s) and
    # unstable above, so the least damping changes sign between 80 and 90 m/s.
    assert main(["damping", "--preset", "reference", "--speed", "80"]) == 0
    assert "least damping +" in capsys.readouterr().out
    assert main(["damping", "--preset", "reference", "--speed", "90"]) == 0
    assert "least damping -" in capsys.readouterr().out
    assert main(["damping", "--speed", "0"]) == 2
    assert "--speed: Input should be greater than or equal to 1" in capsys.readouterr().err


def test_a_cli_run_resumes_after_its_stored_records(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A sweep cut short (its resume file holds the first records) continues where it stopped
    and writes the document of an uninterrupted run."""
    request = [
        "sweep",
        "--from",
        "90",
        "--to",
        "92",
        "--step",
        "0.5",
        "--direction",
        "both",
        "--transient",
        "1",
        "--record",
        "1",
        "--quiet",
    ]
    whole, log = tmp_path / "whole.json", tmp_path / "run.jsonl"
    assert main([*request, "--out", str(whole), "--resume", str(log)]) == 0
    lines = log.read_text().splitlines()
    assert len(lines) == 1 + 10  # the request, then the records
    log.write_text("\n".join(lines[:8]) + "\n")  # as a crash after 7 records leaves it
    resumed = tmp_path / "resumed.json"
    assert main([*request, "--out", str(resumed), "--resume", str(log)]) == 0
    assert "resuming after 7 stored records" in capsys.readouterr().out
    assert json.loads(resumed.read_text()) == json.loads(whole.read_text())
    assert len(log.read_text().splitlines()) == 11
    # Another request with the same file is refused.
    assert main([*request[:-1], "--dv", "1", "--resume", str(log)]) == 2
    assert "holds another sweep request" in capsys.readouterr().err


@pytest.mark.parametrize("name", list(REQUESTS))
def test_the_form_hints_word_every_choice_and_start_from_valid_values(name: str) -> None:
    """A study's form on the page (its options' layout hints): a label and a row for each,
    words for each value of a choice, and values to start from that its options take."""
    study = registry.get(name)
    properties = study.options.model_json_schema()["properties"]
    starts = {}
    for option, schema in properties.items():
        hints = schema.get(FORM)
        if hints is None:
            continue
        assert hints["label"] and isinstance(hints["row"], int), option
        if "choices" in hints:
            assert set(hints["choices"]) == set(schema["enum"]), option
        if "start" in hints:
            starts[option] = hints["start"]
    study.parse({**REQUESTS[name], **starts})  # (raises where one is not valid)
