"""User presets: stored in the job store (both implementations; an older file gains the
table), saved, listed, read and deleted through the API with BogieParams' ranges, the token
for writes, and used by name in jobs, whose records are the core's with those values."""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from app.jobs.service import finite_json
from app.jobs.store import (
    InMemoryJobStore,
    JobStore,
    PresetExists,
    SQLiteJobStore,
    StoredPreset,
    UnknownPreset,
)
from app.main import create_app
from app.settings import load_settings
from bogie import BogieParams, presets
from bogie.studies.sweep import SweepOptions, record_to_dict, sweep
from tests.app.conftest import BASE_URL, submit, wait_for

MINE = presets.get("reference").replace(mu=0.3, kpy=2.5e6, spin_preload=False)
TOKEN = "a-token-of-16-chars-at-least"
TINY_SWEEP = {
    "kind": "sweep",
    "v_start": 90.0,
    "v_end": 91.0,
    "dv": 0.5,
    "direction": "both",
    "transient": 1.0,
    "record": 1.0,
}


@pytest.fixture(params=["memory", "sqlite"])
def store(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[JobStore]:
    made: JobStore = (
        InMemoryJobStore()
        if request.param == "memory"
        else SQLiteJobStore(tmp_path / "jobs.sqlite")
    )
    yield made
    made.close()


def test_the_store_keeps_presets_by_name(store: JobStore) -> None:
    saved = store.add_preset(StoredPreset("mine", MINE.model_dump(), "softer"))
    assert saved.values == MINE.model_dump() and saved.description == "softer"
    store.add_preset(StoredPreset("alpha", presets.get("gao2012").model_dump()))
    assert [p.name for p in store.list_presets()] == ["alpha", "mine"]
    assert store.get_preset("mine") == saved
    with pytest.raises(PresetExists):
        store.add_preset(StoredPreset("mine", presets.get("gao2012").model_dump()))
    assert store.get_preset("mine").values == MINE.model_dump()  # not overwritten
    store.delete_preset("mine")
    with pytest.raises(UnknownPreset):
        store.get_preset("mine")
    with pytest.raises(UnknownPreset):
        store.delete_preset("mine")
    assert [p.name for p in store.list_presets()] == ["alpha"]


def test_presets_survive_a_restart_and_an_older_file_gains_the_table(tmp_path: Path) -> None:
    path = tmp_path / "old.sqlite"
    old = sqlite3.connect(path)  # a file of the release before presets: jobs and records only
    old.executescript("""
        CREATE TABLE jobs (id TEXT PRIMARY KEY, kind TEXT NOT NULL, spec TEXT NOT NULL,
            status TEXT NOT NULL, created REAL NOT NULL, started REAL, finished REAL,
            error TEXT, done INTEGER NOT NULL DEFAULT 0, total INTEGER NOT NULL DEFAULT 0,
            records INTEGER NOT NULL DEFAULT 0, starts INTEGER NOT NULL DEFAULT 0);
        CREATE TABLE records (job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
            sequence INTEGER NOT NULL, payload TEXT NOT NULL, PRIMARY KEY (job_id, sequence));
    """)
    old.execute(
        "INSERT INTO jobs (id, kind, spec, status, created) VALUES (?,?,?,?,?)",
        ("a" * 32, "sweep", json.dumps({"kind": "sweep"}), "succeeded", 1.0),
    )
    old.commit()
    old.close()
    store = SQLiteJobStore(path)
    assert store.list_presets() == [] and store.get("a" * 32).kind == "sweep"
    store.add_preset(StoredPreset("mine", MINE.model_dump()))
    store.close()
    again = SQLiteJobStore(path)
    assert again.get_preset("mine").values == MINE.model_dump()
    again.close()


@pytest.fixture
def api(tmp_path: Path) -> Iterator[TestClient]:
    """The service on an SQLite file, jobs computed in its threads (SerialExecutor)."""
    from bogie.dynamics.executors import SerialExecutor

    app = create_app(
        load_settings(database=tmp_path / "jobs.sqlite", workers=1), executor=SerialExecutor()
    )
    with TestClient(app, base_url=BASE_URL) as client:
        yield client


def save(client: TestClient, name: str, params: BogieParams, **headers: str) -> Any:
    body = {"name": name, "description": "mine", "values": params.model_dump()}
    return client.post("/api/v1/presets", json=body, headers=headers)


def test_a_user_preset_is_saved_listed_read_and_deleted(api: TestClient) -> None:
    response = save(api, "mine", MINE)
    assert response.status_code == 201, response.text
    created = response.json()
    assert created["name"] == "mine" and created["user"] is True
    assert created["values"] == MINE.model_dump()
    listed = api.get("/api/v1/presets").json()
    assert listed == {
        "presets": [*presets.names(), "mine"],
        "default": presets.DEFAULT,
        "user": ["mine"],
    }
    read = api.get("/api/v1/presets/mine").json()
    assert read == created and read["units"]["mu"] == "-"
    # The parameters with the groups of docs/model.md section 7, from the core's table, in its
    # order.
    assert read["parameters"] == BogieParams.table()
    assert {p["group"] for p in read["parameters"]} == {
        "contact",
        "masses and inertias",
        "primary suspension",
        "secondary suspension",
        "geometry",
    }
    assert api.get("/api/v1/presets/reference").json()["user"] is False
    assert api.delete("/api/v1/presets/mine").status_code == 204
    assert api.get("/api/v1/presets/mine").status_code == 404
    assert api.delete("/api/v1/presets/mine").status_code == 404
    assert api.get("/api/v1/presets").json()["user"] == []


def test_a_name_that_is_taken_is_409_and_keeps_the_first(api: TestClient) -> None:
    assert save(api, "mine", MINE).status_code == 201
    again = save(api, "mine", presets.get("gao2012"))
    assert again.status_code == 409 and "'mine' exists" in again.json()["detail"]
    shipped = save(api, "reference", MINE)
    assert shipped.status_code == 409 and "shipped preset" in shipped.json()["detail"]
    assert api.get("/api/v1/presets/mine").json()["values"] == MINE.model_dump()
    assert api.get("/api/v1/presets/reference").json()["values"] == (
        presets.get("reference").model_dump()
    )


@pytest.mark.parametrize(
    ("what", "change", "field", "words"),
    [
        ("friction out of range", {"mu": -0.1}, "mu", "greater than 0"),
        ("mass too large", {"mw": 1e9}, "mw", "less than or equal to 100000"),
        ("stiffness as text", {"kpy": "stiff"}, "kpy", "valid number"),
        ("unknown parameter", {"m_w": 1.0}, "m_w", "Extra inputs are not permitted"),
        ("variant not a flag", {"spin_preload": "maybe"}, "spin_preload", "valid boolean"),
    ],
)
def test_values_out_of_their_ranges_are_422_per_field(
    api: TestClient, what: str, change: dict[str, Any], field: str, words: str
) -> None:
    body = {"name": "mine", "values": {**MINE.model_dump(), **change}}
    response = api.post("/api/v1/presets", json=body)
    assert response.status_code == 422, (what, response.text)
    errors = response.json()["detail"]
    assert [e["loc"] for e in errors] == [["body", "values", field]], errors
    assert words in errors[0]["msg"]
    assert api.get("/api/v1/presets").json()["user"] == []


def test_a_parameter_set_is_checked_without_being_saved(api: TestClient) -> None:
    good = api.post("/api/v1/presets/check", json={"values": MINE.model_dump()})
    assert good.status_code == 200 and good.json() == {"values": MINE.model_dump()}
    bad = api.post("/api/v1/presets/check", json={"values": {**MINE.model_dump(), "eta": 0}})
    assert bad.status_code == 422
    assert [e["loc"] for e in bad.json()["detail"]] == [["body", "values", "eta"]]
    assert api.get("/api/v1/presets").json()["user"] == []


def test_a_missing_value_is_422_naming_it(api: TestClient) -> None:
    values = {k: v for k, v in MINE.model_dump().items() if k != "eta"}
    errors = api.post("/api/v1/presets", json={"name": "mine", "values": values}).json()["detail"]
    assert [(e["loc"], e["msg"]) for e in errors] == [(["body", "values", "eta"], "Field required")]


@pytest.mark.parametrize(
    ("name", "words"),
    [
        ("", "needs a name"),
        ("   ", "needs a name"),
        ("two words", "got 'two words'"),
        ("../etc", "letter or digit"),
        ("x" * 65, "at most 64"),
    ],
)
def test_an_empty_or_invalid_name_is_422(api: TestClient, name: str, words: str) -> None:
    response = save(api, name, MINE)
    assert response.status_code == 422
    errors = response.json()["detail"]
    assert errors[0]["loc"] == ["body", "name"] and words in errors[0]["msg"], errors
    assert api.get("/api/v1/presets").json()["user"] == []


def test_a_shipped_preset_is_read_only(api: TestClient) -> None:
    response = api.delete("/api/v1/presets/reference")
    assert response.status_code == 403
    assert response.json()["detail"] == (
        "'reference' is a shipped preset: it is read-only (only user presets can be deleted)"
    )
    assert api.get("/api/v1/presets/reference").status_code == 200


def test_writes_need_the_token_and_user_presets_are_read_as_jobs_are(tmp_path: Path) -> None:
    """With a token (reads closed): the shipped presets are public, a user's are read with
    the token only (listed to those who may read them); with BOGIE_OPEN_READS, by anyone."""
    from bogie.dynamics.executors import SerialExecutor

    app = create_app(
        load_settings(database=tmp_path / "jobs.sqlite", workers=1, token=TOKEN),
        executor=SerialExecutor(),
    )
    with TestClient(app, base_url=BASE_URL) as client:
        assert save(client, "mine", MINE).status_code == 401
        wrong = save(client, "mine", MINE, authorization="Bearer not-the-token-at-all")
        assert wrong.status_code == 403
        assert client.get("/api/v1/presets").json()["user"] == []
        good = {"authorization": f"Bearer {TOKEN}"}
        assert save(client, "mine", MINE, **good).status_code == 201
        assert client.get("/api/v1/presets/mine").status_code == 401
        assert client.get("/api/v1/presets/nothing").status_code == 401  # (no name probing)
        assert client.get("/api/v1/presets/mine", headers=good).json()["user"] is True
        assert client.get("/api/v1/presets").json()["user"] == []
        listed = client.get("/api/v1/presets", headers=good).json()
        assert listed["user"] == ["mine"] and listed["presets"][-1] == "mine"
        assert client.get("/api/v1/presets/reference").status_code == 200  # shipped: public
        assert client.delete("/api/v1/presets/mine").status_code == 401
        assert client.delete("/api/v1/presets/mine", headers=good).status_code == 204
    open_reads = load_settings(
        database=tmp_path / "open.sqlite", workers=1, token=TOKEN, open_reads=True
    )
    with TestClient(create_app(open_reads, executor=SerialExecutor()), base_url=BASE_URL) as c:
        assert save(c, "mine", MINE, **good).status_code == 201
        assert c.get("/api/v1/presets/mine").status_code == 200
        assert c.get("/api/v1/presets").json()["user"] == ["mine"]


def test_a_job_names_a_user_preset_and_computes_what_the_core_does(api: TestClient) -> None:
    assert save(api, "mine", MINE).status_code == 201
    job = submit(api, TINY_SWEEP | {"params": {"preset": "mine", "overrides": {"mu": 0.25}}})
    # The stored request carries the values: the job does not need the preset any more.
    assert job["spec"]["params"] == {
        "preset": "mine",
        "values": MINE.model_dump(),
        "overrides": {"mu": 0.25},
    }
    assert api.delete("/api/v1/presets/mine").status_code == 204
    wait_for(api, job["id"], "succeeded")
    result = api.get(f"/api/v1/jobs/{job['id']}/result").json()
    expected_params = MINE.replace(mu=0.25)
    assert result["settings"]["params"] == job["spec"]["params"]
    expected = [
        finite_json(record_to_dict(r, ("yt", "yw1")))
        for r in sweep(
            expected_params,
            SweepOptions(
                v_start=90.0, v_end=91.0, dv=0.5, direction="both", transient=1.0, record=1.0
            ),
        )
    ]
    key = lambda r: (r["direction"], r["index"])  # noqa: E731
    assert sorted(result["records"], key=key) == sorted(expected, key=key)
    # A shipped preset's job is stored as before (no values).
    shipped = submit(api, TINY_SWEEP | {"v_end": 90.0, "params": {"preset": "reference"}})
    assert shipped["spec"]["params"] == {"preset": "reference", "overrides": {}}


def test_every_study_reads_a_preset_s_values_in_place_of_a_shipped_one() -> None:
    """``params.values`` (what the service puts in for a user preset) in the core's studies,
    the calibration's own request too, and back out of its document."""
    from bogie.studies import registry
    from bogie.studies.calibrate import request_record

    params = {"preset": "mine", "values": MINE.model_dump(), "overrides": {"mu": 0.2}}
    calibration = registry.get("calibration").parse(
        {
            "params": params,
            "unknowns": [{"name": "kpy", "low": 1e6, "high": 1e7}],
            "targets": [{"quantity": "hopf_speed", "value": 80.0}],
        }
    )
    assert calibration.params.build() == MINE.replace(mu=0.2)
    assert request_record(calibration)["params"] == params
    sweep_options = registry.get("sweep").parse(
        {"params": params, "v_start": 90, "v_end": 91, "dv": 0.5}
    )
    assert sweep_options.params.build() == MINE.replace(mu=0.2)
    assert sweep_options.model_dump(mode="json")["params"] == params
    # A shipped preset's name goes with its own values only (see the 422 below).
    shipped = {"preset": "reference", "values": presets.get("reference").model_dump()}
    request = {"params": shipped, "v_start": 90, "v_end": 91, "dv": 0.5}
    assert registry.get("sweep").parse(request).params.build() == presets.get("reference")


def test_a_job_naming_an_unknown_preset_is_422_and_not_created(api: TestClient) -> None:
    assert save(api, "mine", MINE).status_code == 201
    for params, words in (
        (
            {"preset": "yours"},
            "unknown preset 'yours'; known: gao2012, gao2012-v1, reference; user presets: mine",
        ),
        ({"preset": "mine", "overrides": {"mu": -1.0}}, "mu: Input should be greater than 0"),
        ({"preset": "../mine"}, "String should match pattern"),
        (
            {"preset": "reference", "values": MINE.model_dump()},
            "values are not those of the shipped preset 'reference'",
        ),
        ({"preset": "mine\udfff"}, "Input should be a valid string"),
    ):
        body = json.dumps(TINY_SWEEP | {"params": params})  # (a lone surrogate escaped)
        response = api.post(
            "/api/v1/jobs", content=body, headers={"content-type": "application/json"}
        )
        assert response.status_code == 422, response.text
        text = " ".join(f"{e['loc']} {e['msg']}" for e in response.json()["detail"])
        assert "params" in text and words in text, text
    assert api.get("/api/v1/jobs").json()["jobs"] == []


CALIBRATION = {
    "kind": "calibration",
    "unknowns": [{"name": "kpy", "low": 1e6, "high": 1e7}],
    "targets": [{"quantity": "hopf_speed", "value": 80.0}],
    "max_evaluations": 2,
}


def test_a_calibration_job_reads_its_bogie_as_a_sweep_job_does(api: TestClient) -> None:
    """One reading of ``params`` (the catalog's user presets, then ParamsSpec): a bad bogie is
    the same 422 for a calibration as for a sweep, an unknown name said in the core's words
    (``presets.unknown_message``) with the user presets added, a user preset's values put in."""

    def refused(params: dict[str, Any]) -> list[tuple[list[str], str]]:
        answers = [
            api.post("/api/v1/jobs", json=body | {"params": params})
            for body in (TINY_SWEEP, CALIBRATION)
        ]
        assert [a.status_code for a in answers] == [422, 422], params
        sweep, calibration = (
            [(e["loc"][2:], e["msg"]) for e in a.json()["detail"]] for a in answers
        )
        assert sweep == calibration, params
        return sweep

    unknown = f"Value error, {presets.unknown_message('yours')}"
    assert refused({"preset": "yours"}) == [(["params"], f"{unknown}; no user presets")]
    assert save(api, "mine", MINE).status_code == 201
    assert refused({"preset": "yours"}) == [(["params"], f"{unknown}; user presets: mine")]
    for params in (
        {"preset": "mine", "overrides": {"mu": -1.0}},
        {"preset": "mine", "values": MINE.replace(mu=0.1).model_dump()},
        {"preset": "reference", "values": MINE.model_dump()},
        {"preset": "../mine"},
        {"overrides": {"m_w": 1.0}},
    ):
        refused(params)
    assert api.get("/api/v1/jobs").json()["jobs"] == []
    for body in (TINY_SWEEP, CALIBRATION):
        job = submit(api, body | {"params": {"preset": "mine", "overrides": {"mu": 0.25}}})
        assert job["spec"]["params"] == {
            "preset": "mine",
            "values": MINE.model_dump(),
            "overrides": {"mu": 0.25},
        }


def test_a_user_presets_name_never_stands_for_other_values(api: TestClient) -> None:
    assert save(api, "mine", MINE).status_code == 201
    other = MINE.replace(mu=0.1).model_dump()
    refused = api.post(
        "/api/v1/jobs", json=TINY_SWEEP | {"params": {"preset": "mine", "values": other}}
    )
    assert refused.status_code == 422
    assert "not those of the user preset 'mine'" in json.dumps(refused.json())
    same = {"preset": "mine", "values": MINE.model_dump()}  # a stored job's spec, submitted again
    assert api.post("/api/v1/jobs", json=TINY_SWEEP | {"params": same}).status_code == 201
    assert api.get("/api/v1/jobs").json()["jobs"][0]["spec"]["params"]["values"] == same["values"]


def test_the_number_of_user_presets_is_bounded(tmp_path: Path) -> None:
    from bogie.dynamics.executors import SerialExecutor

    settings = load_settings(database=tmp_path / "jobs.sqlite", workers=1, max_user_presets=2)
    with TestClient(create_app(settings, executor=SerialExecutor()), base_url=BASE_URL) as c:
        assert [save(c, name, MINE).status_code for name in ("a", "b")] == [201, 201]
        full = save(c, "c", MINE)
        assert full.status_code == 507 and "BOGIE_MAX_USER_PRESETS" in full.json()["detail"]
        assert c.delete("/api/v1/presets/a").status_code == 204
        assert save(c, "c", MINE).status_code == 201
