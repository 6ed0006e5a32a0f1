"""The parameter editor in a real browser against a real server: every parameter grouped as
the API serves it beside the preset's value; a preset saved from the page is what a sweep then
uses (its records are the core's with those values); bad input (a value out of range, an empty
or taken name, an unreadable file) shows next to its field and saves and runs nothing; a
parameter set goes out as JSON and comes back in."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx2
import pytest

from app.jobs.service import finite_json
from bogie import BogieParams, presets
from bogie.cli import build_parser, main, request
from bogie.studies.options import ParamsSpec
from bogie.studies.sweep import SweepOptions, record_to_dict, sweep
from tests.app.live import LiveServer
from tests.frontend.test_dashboard import (
    browser,  # noqa: F401  (the module's chromium)
    opened,
    run_sweep,
    wait_status,
)

pytestmark = pytest.mark.slow
TINY = {"v_start": "90", "v_end": "91", "dv": "0.5", "transient": "1", "record": "1"}
SIMULATE = ["simulate", "--speed", "100", "--t-end", "0.1", "--sample-rate", "0"]


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    live = LiveServer(tmp_path_factory.mktemp("editor") / "jobs.sqlite").start()
    yield live
    live.stop()


@pytest.fixture
def page(browser: Any, server: LiveServer) -> Iterator[Any]:  # noqa: F811
    with opened(browser, server) as (page, errors):
        page.click("#editor-view summary")
        yield page
    for name in httpx2.get(f"{server.url}/api/v1/presets", timeout=10).json()["user"]:
        httpx2.delete(f"{server.url}/api/v1/presets/{name}", timeout=10)
    # The only console errors allowed: the refusals (422, 409) the bad-input tests provoke.
    assert [e for e in errors if "422" not in e and "409" not in e] == []


def edit(page: Any, name: str, value: str) -> None:
    page.fill(f"[data-parameter={name}]", value)
    page.dispatch_event(f"[data-parameter={name}]", "change")


def wait_saved(page: Any, name: str) -> None:
    """Until the page says the preset is saved: it says so once the editor shows it."""
    page.wait_for_function(
        f"document.querySelector('#editor-status').textContent === 'saved as user preset {name}'"
    )
    assert page.input_value("#preset") == name


def error_of(page: Any, name: str) -> str:
    return str(page.inner_text(f"[data-error={name}]"))


def jobs(server: LiveServer) -> list[Any]:
    response = httpx2.get(f"{server.url}/api/v1/jobs", params={"limit": 500}, timeout=10)
    return list(response.json()["jobs"])


def user_presets(server: LiveServer, token: str | None = None) -> list[str]:
    headers = {"authorization": f"Bearer {token}"} if token else {}
    answer = httpx2.get(f"{server.url}/api/v1/presets", headers=headers, timeout=10)
    return list(answer.json()["user"])


def test_every_parameter_is_listed_by_group_beside_the_preset(
    page: Any, server: LiveServer
) -> None:
    rows = page.eval_on_selector_all(
        "#editor-table tbody tr",
        "rs => rs.map(r => r.dataset.name ? [r.dataset.name, ...[...r.cells].slice(1, 5).map("
        "c => c.textContent), r.querySelector('[data-parameter]').value] : r.textContent)",
    )
    groups = [row for row in rows if isinstance(row, str)]
    assert groups == [
        "contact",
        "masses and inertias",
        "primary suspension",
        "secondary suspension",
        "geometry",
    ]
    values = presets.get(presets.DEFAULT).model_dump()
    table = [row for row in BogieParams.table()]
    listed = [row for row in rows if isinstance(row, list)]
    assert [row[0] for row in listed] == [row["name"] for row in table]
    for row, expected in zip(listed, table, strict=True):
        name, meaning, unit, allowed, preset, edited = row
        assert (meaning, unit, allowed) == (
            expected["meaning"],
            expected["unit"],
            expected["allowed"],
        )
        shown = str(values[name]).lower()
        assert preset == edited == (shown[:-2] if shown.endswith(".0") else shown), name
    # Group rows come before their parameters: contact first, geometry last.
    assert rows.index("contact") < rows.index(listed[0]) and rows[-1][0] == "hbt"
    assert page.inner_text("#editor-summary") == f"{presets.DEFAULT} (shipped preset)"
    edit(page, "kpy", "2.5e6")
    page.wait_for_selector("#editor-table tr.edited[data-name=kpy]")
    assert page.input_value("textarea[name=overrides]") == "kpy=2500000"
    page.screenshot(path=str(Path(server.database).with_name("editor.png")), full_page=True)


def test_a_preset_saved_from_the_page_is_what_a_sweep_uses(page: Any, server: LiveServer) -> None:
    edit(page, "mu", "0.3")
    edit(page, "kpy", "2.5e6")
    page.select_option("[data-parameter=spin_preload]", "true")
    page.dispatch_event("[data-parameter=spin_preload]", "change")
    assert page.input_value("textarea[name=overrides]") == "mu=0.3\nspin_preload=1\nkpy=2500000"
    page.fill("#editor-name", "softer")
    page.click("#editor-save")
    wait_saved(page, "softer")
    expected = presets.get(presets.DEFAULT).replace(mu=0.3, kpy=2.5e6, spin_preload=True)
    stored = httpx2.get(f"{server.url}/api/v1/presets/softer", timeout=10).json()
    assert stored["user"] is True and stored["values"] == expected.model_dump()
    # The preset holds the edits now: no overrides left, nothing marked.
    assert page.input_value("textarea[name=overrides]") == ""
    assert page.inner_text("#editor-summary") == "softer (user preset)"
    assert page.eval_on_selector_all("#editor-table tr.edited", "rs => rs.length") == 0
    run_sweep(page, **TINY)
    wait_status(page, "succeeded")
    job_id = page.evaluate("window.bogieLab.sweep.id")
    job = httpx2.get(f"{server.url}/api/v1/jobs/{job_id}", timeout=10).json()
    assert job["spec"]["params"] == {
        "preset": "softer",
        "values": expected.model_dump(),
        "overrides": {},
    }
    records = httpx2.get(f"{server.url}/api/v1/jobs/{job_id}/result", timeout=30).json()["records"]
    core = [
        finite_json(record_to_dict(r, ("yt", "yw1")))
        for r in sweep(
            expected, SweepOptions(**{k: float(v) for k, v in TINY.items()}, direction="both")
        )
    ]
    key = lambda r: (r["direction"], r["index"])  # noqa: E731
    assert len(records) == 6 and sorted(records, key=key) == sorted(core, key=key)
    # Deleted from the page: gone from the service and the form, the default chosen again.
    page.click("#editor-delete")
    page.wait_for_function(f"document.querySelector('#preset').value === '{presets.DEFAULT}'")
    assert user_presets(server) == []
    options = page.eval_on_selector_all("#preset option", "os => os.map(o => o.value)")
    assert options == presets.names()


def test_bad_input_shows_next_to_its_field_and_nothing_is_saved_or_run(
    page: Any, server: LiveServer
) -> None:
    before = len(jobs(server))
    # A value out of its range: the API's message beside it, at once and on saving.
    edit(page, "mu", "-1")
    page.wait_for_function("document.querySelector('[data-error=mu]').textContent !== ''")
    assert error_of(page, "mu") == "Input should be greater than 0"
    edit(page, "mw", "heavy")
    page.wait_for_function("document.querySelector('[data-error=mw]').textContent !== ''")
    assert "valid number" in error_of(page, "mw") and error_of(page, "mu") != ""
    page.fill("#editor-name", "broken")
    page.click("#editor-save")
    page.wait_for_function(
        "document.querySelector('#editor-status').textContent.includes('not saved')"
    )
    assert error_of(page, "mu") == "Input should be greater than 0"
    run_sweep(page, **TINY)
    # The sweep form sends the edits as its overrides: refused with the field named.
    page.wait_for_function("document.querySelector('#form-errors').textContent.includes('mw')")
    assert "params.overrides" in page.inner_text("#form-errors")
    page.click("#editor-reset")
    page.wait_for_function("document.querySelector('[data-error=mu]').textContent === ''")
    assert page.input_value("textarea[name=overrides]") == ""
    # An empty name, a shipped preset's name, a user preset's name.
    for name, words in (
        ("", "a preset needs a name"),
        ("  ", "a preset needs a name"),
        ("two words", "a preset's name is a letter or digit"),
        (presets.DEFAULT, "is a shipped preset"),
    ):
        page.fill("#editor-name", name)
        page.click("#editor-save")
        page.wait_for_function(
            f"document.querySelector('#editor-name-error').textContent.includes({words!r})"
        )
    assert user_presets(server) == []
    page.fill("#editor-name", "mine")
    page.click("#editor-save")
    wait_saved(page, "mine")
    page.fill("#editor-name", "mine")
    page.click("#editor-save")
    page.wait_for_function(
        "document.querySelector('#editor-name-error').textContent.includes("
        "\"a user preset 'mine' exists\")"
    )
    assert user_presets(server) == ["mine"]
    # A file that is not JSON, one of unknown names: said beside the file input, no change.
    edit(page, "kpy", "2.5e6")
    for content, words in (
        (b"{not json", "cannot be read: "),
        (b'{"values": {"stiffness": 1}}', "unknown parameters: stiffness"),
        (b"[1, 2]", "no object of parameter values"),
    ):
        broken = {"name": "broken.json", "mimeType": "application/json", "buffer": content}
        page.set_input_files("#editor-import", files=[broken])
        page.wait_for_function(
            f"document.querySelector('#editor-import-error').textContent.includes({words!r})"
        )
        assert page.input_value("textarea[name=overrides]") == "kpy=2500000"
    assert len(jobs(server)) == before
    page.screenshot(path=str(Path(server.database).with_name("editor-errors.png")), full_page=True)


def test_a_parameter_set_is_exported_and_imported_as_json(
    page: Any, server: LiveServer, tmp_path: Path
) -> None:
    edit(page, "eta", "0.008")
    edit(page, "csy", "25000")
    with page.expect_download() as download:
        page.click("#editor-export")
    exported = json.loads(Path(download.value.path()).read_text())
    expected = presets.get(presets.DEFAULT).replace(eta=0.008, csy=25000.0).model_dump()
    assert exported["name"] == presets.DEFAULT and exported["values"] == expected
    page.click("#editor-reset")
    assert page.input_value("textarea[name=overrides]") == ""
    # The exported file back in: the same edits. (It is also the body of POST /presets.)
    file = tmp_path / "set.json"
    file.write_text(json.dumps(exported))
    page.set_input_files("#editor-import", str(file))
    page.wait_for_function("document.querySelector('#editor-status').textContent.includes('38')")
    assert page.input_value("textarea[name=overrides]") == "eta=0.008\ncsy=25000"
    # A file of some values only: those change, the others keep theirs.
    file.write_text(json.dumps({"mu": 0.2}))
    page.set_input_files("#editor-import", str(file))
    page.wait_for_function("document.querySelector('#editor-status').textContent.includes('1 ')")
    assert page.input_value("textarea[name=overrides]") == "eta=0.008\nmu=0.2\ncsy=25000"
    response = httpx2.post(
        f"{server.url}/api/v1/presets", json={**exported, "name": "from-file"}, timeout=10
    )
    assert response.status_code == 201 and response.json()["values"] == expected


def test_saving_needs_the_token_of_a_service_that_has_one(
    browser: Any,  # noqa: F811
    tmp_path_factory: pytest.TempPathFactory,
) -> None:
    server = LiveServer(
        tmp_path_factory.mktemp("editor-token") / "jobs.sqlite",
        workers=1,
        BOGIE_TOKEN="s3cret-s3cret-s3cret",
    ).start()
    page = browser.new_page(viewport={"width": 1400, "height": 1000}, bypass_csp=True)
    try:
        page.goto(server.url)
        page.wait_for_function("document.body.dataset.ready === 'true'", timeout=30_000)
        page.click("#editor-view summary")
        edit(page, "mu", "0.3")
        page.fill("#editor-name", "mine")
        page.click("#editor-save")
        page.wait_for_function(
            "document.querySelector('#editor-name-error').textContent === "
            "'this endpoint needs a bearer token'"
        )
        assert user_presets(server, "s3cret-s3cret-s3cret") == []
        page.fill("#token", "s3cret-s3cret-s3cret")
        page.dispatch_event("#token", "change")
        page.click("#editor-save")
        wait_saved(page, "mine")
        assert user_presets(server, "s3cret-s3cret-s3cret") == ["mine"]
        assert user_presets(server) == []  # a user's presets are read with the token
        # A page opened anew lists it once it has the token (kept for the session).
        page.reload()
        page.wait_for_function("document.body.dataset.ready === 'true'", timeout=30_000)
        options = page.eval_on_selector_all("#preset option", "os => os.map(o => o.value)")
        assert "mine" in options
    finally:
        page.close()
        server.stop()


def test_the_command_line_reads_the_editors_export_and_its_saved_preset(
    page: Any,
    server: LiveServer,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The file "Export JSON" downloads, given to ``bogie simulate --params``, is the request
    the page sends with those edits; the preset "Save" makes, read by ``--server URL --preset
    NAME``, is the one a sweep from the page uses."""

    def cli(*argv: str) -> tuple[ParamsSpec, dict[str, Any]]:
        args = build_parser().parse_args([*SIMULATE, *argv])
        assert main([*SIMULATE, *argv, "--json"]) == 0
        return request(args.study, args).params, json.loads(capsys.readouterr().out)["params"]

    def page_sends() -> ParamsSpec:
        run_sweep(page, **TINY)
        wait_status(page, "succeeded")
        job_id = page.evaluate("window.bogieLab.sweep.id")
        job = httpx2.get(f"{server.url}/api/v1/jobs/{job_id}", timeout=10).json()
        return ParamsSpec(**job["spec"]["params"])

    monkeypatch.delenv("BOGIE_TOKEN", raising=False)
    edit(page, "eta", "0.008")
    page.select_option("[data-parameter=spin_preload]", "true")
    page.dispatch_event("[data-parameter=spin_preload]", "change")
    with page.expect_download() as download:
        page.click("#editor-export")
    exported = Path(download.value.path())
    expected = presets.get(presets.DEFAULT).replace(eta=0.008, spin_preload=True)
    spec, simulated = cli("--params", str(exported))
    assert simulated == expected.model_dump() and spec.build() == expected
    assert spec == page_sends() == ParamsSpec(overrides={"eta": 0.008, "spin_preload": 1})
    # Saved as a user preset, exported again: its name and its values, as the service has them.
    page.fill("#editor-name", "mine")
    page.click("#editor-save")
    wait_saved(page, "mine")
    assert page.input_value("#preset") == "mine"
    assert page.input_value("#sweep-form textarea[name=overrides]") == ""
    with page.expect_download() as download:
        page.click("#editor-export")
    spec, simulated = cli("--params", str(download.value.path()))
    assert spec == ParamsSpec(preset="mine", values=expected)
    assert simulated == expected.model_dump()
    served, simulated = cli("--server", server.url, "--preset", "mine")
    assert served == spec == page_sends() and simulated == expected.model_dump()
    # A value the page would refuse: named where the file has it, exit status 2.
    bad = exported.with_name("bad.json")
    bad.write_text(json.dumps({**json.loads(exported.read_text()), "values": {"kpy": "abc"}}))
    assert main([*SIMULATE, "--params", str(bad)]) == 2
    said = capsys.readouterr().err
    assert f"--params {bad}: values.kpy: Input should be a valid number" in said
