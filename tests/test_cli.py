"""The ``bogie`` command line, in process and as the installed console script."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx2
import numpy as np
import pytest

from bogie import presets, simulate, state
from bogie.cli import build_parser, main, request
from bogie.studies.options import ParamsSpec
from tests.app.live import LiveServer


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_simulate_json_is_the_simulation_result(capsys: pytest.CaptureFixture[str]) -> None:
    data = run_json(
        capsys, "simulate", "--preset", "reference", "--speed", "100", "--t-end", "2", "--json"
    )
    expected = simulate(presets.get("reference"), 100.0, state(yw1=0.012), 2.0, sample_rate=100.0)
    assert data["status"] == "success"
    assert np.array_equal(np.array(data["y_final"]), expected.y_final)
    assert data["crossings"]["t"] == expected.crossings.t.tolist()
    assert len(data["t"]) == 201


def test_params_file_overrides_only_its_fields(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "params.json"
    path.write_text(json.dumps({"mu": 0.3, "k0": 1.46e7}))
    data = run_json(
        capsys,
        "simulate",
        "--preset",
        "reference",
        "--speed",
        "100",
        "--t-end",
        "0.5",
        "--params",
        str(path),
        "--json",
        "--sample-rate",
        "0",
    )
    expected = presets.get("reference").replace(mu=0.3, k0=1.46e7).model_dump()
    assert data["params"] == expected
    assert data["t"] == []


def test_human_summary(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--speed", "100", "--t-end", "1", "--init", "yw1=0.01,yt=0.001"]) == 0
    out = capsys.readouterr().out
    assert "status: success" in out and "Sigma1" in out and "simulated s per s" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--speed", "-1", "--t-end", "1"], "--speed: Input should be greater than or equal to 1"),
        (["--speed", "100", "--t-end", "0"], "--t-end: Input should be greater than 0"),
        (["--speed", "100", "--t-end", "1", "--preset", "nope"], "unknown preset 'nope'"),
        (["--speed", "100", "--t-end", "1", "--init", "yaw=1"], "--disturbance yaw"),
        (["--speed", "100", "--t-end", "1", "--init", "yw1"], "name=value"),
        (["--speed", "100", "--t-end", "1", "--params", "/nonexistent.json"], "cannot read"),
    ],
)
def test_bad_input_exits_2_with_a_message(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["simulate", *argv]) == 2
    assert message in capsys.readouterr().err


def test_bad_parameter_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"mw": -3}))
    assert main(["simulate", "--speed", "100", "--t-end", "1", "--params", str(path)]) == 2
    assert "mw: Input should be greater than 0 (allowed: > 0 and <= 100000 [kg]); got -3" in (
        capsys.readouterr().err
    )
    path.write_text("{not json")
    assert main(["simulate", "--speed", "100", "--t-end", "1", "--params", str(path)]) == 2


def test_numerical_failure_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--speed", "100", "--t-end", "10", "--max-steps", "10"]) == 1
    assert "status: max_steps" in capsys.readouterr().out


def test_console_script(tmp_path: Path) -> None:
    script = shutil.which("bogie", path=str(Path(sys.executable).parent))
    assert script is not None, "the bogie console script is not installed"
    out = tmp_path / "run.json"
    completed = subprocess.run(
        [
            script,
            "simulate",
            "--preset",
            "reference",
            "--speed",
            "100",
            "--t-end",
            "1",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert completed.returncode == 0, completed.stderr
    assert "status: success" in completed.stdout
    assert json.loads(out.read_text())["speed"] == 100.0


def test_sweep_writes_json_csv_html_and_reports_progress(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, csv_path, html = tmp_path / "s.json", tmp_path / "s.csv", tmp_path / "s.html"
    code = main(
        [
            "sweep",
            "--from",
            "40",
            "--to",
            "50",
            "--step",
            "5",
            "--direction",
            "both",
            "--transient",
            "2",
            "--record",
            "3",
            "--out",
            str(out),
            "--csv",
            str(csv_path),
            "--html",
            str(html),
        ]
    )
    assert code == 0
    captured = capsys.readouterr()
    assert "sweep: 6/6 speeds (100%)" in captured.err
    assert "up sweep:" in captured.out and "down sweep:" in captured.out
    assert "stationary" in captured.out
    data = json.loads(out.read_text())
    assert data["format"] == "bogie.sweep" and len(data["records"]) == 6
    assert data["settings"]["direction"] == "both"
    assert data["settings"]["classify"]["cluster_tol"] == 2e-3
    assert csv_path.read_text().startswith("direction,speed,section,yt,yw1,classification")
    page = html.read_text()
    assert page.startswith("<html>") and "plotly" in page
    assert "R(\\u03a32)" in page  # a trace name, JSON-escaped


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--from", "100", "--to", "110", "--step", "0"], "dv must be non-zero"),
        (["--from", "110", "--to", "100", "--step", "1"], "dv must have the sign"),
        (["--from", "100", "--to", "101", "--step", "1", "--keep", "yt,zz"], "keep"),
        (["--from", "100", "--to", "101", "--step", "1", "--record", "0"], "record"),
        (["--from", "100", "--to", "101", "--step", "1", "--classify", "nope=1"], "--classify"),
        (
            ["--from", "100", "--to", "101", "--step", "1", "--classify", "cluster_tol=0"],
            "cluster_tol must be finite and > 0",
        ),
    ],
)
def test_sweep_bad_input_exits_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["sweep", *argv]) == 2
    assert message in capsys.readouterr().err


def test_analyze_writes_json_and_html(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, html = tmp_path / "a.json", tmp_path / "a.html"
    code = main(
        [
            "analyze",
            "--speed",
            "95",
            "--transient",
            "5",
            "--record",
            "5",
            "--lyapunov",
            "2",
            "--out",
            str(out),
            "--html",
            str(html),
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "V = 95 m/s: periodic 1/1, symmetric" in printed and "Lyapunov exponents" in printed
    assert json.loads(out.read_text())["lyapunov"]["exponents"][1] < 0
    assert "plotly" in html.read_text()
    assert main(["analyze", "--speed", "95", "--lyapunov", "20"]) == 2


def test_continue_hopf_and_root_locus(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, html = tmp_path / "c.json", tmp_path / "c.html"
    assert main(["stationary", "--preset", "reference"]) == 0
    assert "Hopf point of the stationary solution: V = 84.929" in capsys.readouterr().out
    assert (
        main(
            [
                "stationary",
                "--preset",
                "reference",
                "--v-min",
                "60",
                "--v-max",
                "100",
                "--step",
                "5",
                "--out",
                str(out),
                "--html",
                str(html),
            ]
        )
        == 0
    )
    data = json.loads(out.read_text())
    assert data["format"] == "bogie.continuation" and data["version"] == 2
    assert data["hopf"]["value"] == pytest.approx(84.929066, abs=1e-5)
    assert data["hopf"]["hopf_type"] == "supercritical"
    assert [p["value"] for p in data["branch_stationary"]] == [60.0 + 5 * k for k in range(9)]
    assert "plotly" in html.read_text()
    assert main(["stationary", "--preset", "reference", "--v-min", "10", "--v-max", "50"]) == 2


def test_continue_from_hopf_writes_the_branch(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, html = tmp_path / "b.json", tmp_path / "b.html"
    assert (
        main(
            [
                "continue",
                "--preset",
                "reference",
                "--from-hopf",
                "--max-points",
                "4",
                "--quiet",
                "--out",
                str(out),
                "--html",
                str(html),
            ]
        )
        == 0
    )
    assert "4 points on 1 branch" in capsys.readouterr().out
    branch = json.loads(out.read_text())["branch_periodic"]
    assert len(branch) == 4 and all(abs(p["value"] - 84.93) < 0.1 for p in branch)
    assert len(branch[0]["multipliers"]) == 14 and branch[0]["trivial_multiplier_error"] < 1e-6
    page = html.read_text()
    assert "limit cycles" in page and "root locus" in page and page.count("<script") >= 2


def test_calibrate_fits_as_python_does_and_resumes_from_its_log(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from bogie.studies.calibrate import CalibrationOptions, calibrate

    spec = {
        "unknowns": [{"name": "kpy", "low": 1e6, "high": 1e7}],
        "targets": [{"quantity": "hopf_speed", "value": 82.6, "weight": 10}],
    }
    (tmp_path / "calib.json").write_text(json.dumps(spec))
    python = [item.as_dict() for item in calibrate(CalibrationOptions.model_validate(spec))]
    out, log = tmp_path / "cal.json", tmp_path / "cal.jsonl"
    command = [
        "calibrate",
        "--spec",
        str(tmp_path / "calib.json"),
        "--target",
        "hopf_frequency=2.68",
        "--unknown",
        "ksy=5e4:5e5",
    ]
    assert main([*command[:3], "--log", str(log), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "converged after" in text and "hopf_speed [m/s]" in text and "kpy" in text
    document = json.loads(out.read_text())
    assert document["format"] == "bogie.calibration" and document["finished"]
    assert document["evaluations"] == python[:-1]
    assert document["unknowns"] == python[-1]["unknowns"]  # the CLI answers as Python does
    # Run again: every evaluation comes from the log.
    assert main([*command[:3], "--log", str(log)]) == 0
    again = capsys.readouterr().out
    assert f"resuming after {len(python)} stored records" in again
    assert "   0 start" not in again  # nothing is evaluated again
    # Options add to the --spec file's (two unknowns, two targets); the log is of another request.
    assert main([*command, "--log", str(log)]) == 2
    assert "holds another calibration" in capsys.readouterr().err
    assert main([*command, "--max-evaluations", "3"]) == 1  # the budget ran out first
    assert "not converged after" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--unknown", "kpy", "--target", "hopf_speed=80"], "an unknown is name=low:high"),
        (["--unknown", "kpy=1e6:1e7", "--target", "top_speed=80"], "0.quantity: Input should be"),
        (["--unknown", "kpy=4e6:1e7", "--target", "hopf_speed=80"], "outside its bounds"),
        (
            ["--unknown", "kpy=1e6:1e7", "--target", "fold_speed=75", "--v-max", "85"],
            "the target fold_speed cannot be computed from the start",
        ),
        (["--spec", "missing.json"], "cannot read calibration spec missing.json"),
    ],
)
def test_calibrate_bad_input_exits_2_naming_it(
    arguments: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["calibrate", "--preset", "reference", *arguments]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    "bogie",
    [
        ["--preset", "nope"],
        ["--preset", "no pe"],
        ["--params", "unknown.json"],
        ["--params", "light.json"],
        ["--params", "heavy.json"],
    ],
)
def test_calibrate_refuses_a_bad_bogie_as_a_sweep_does(
    bogie: list[str],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """One reading of the bogie (ParamsSpec): a calibration exits 2 with a sweep's words."""
    monkeypatch.chdir(tmp_path)
    for name, overrides in (
        ("unknown", {"m_w": 1}),
        ("light", {"mw": -1}),
        ("heavy", {"mw": "heavy"}),
    ):
        (tmp_path / f"{name}.json").write_text(json.dumps(overrides))
    sweep = ["sweep", "--v-start", "90", "--v-end", "91", "--dv", "0.5"]
    calibration = ["calibrate", "--unknown", "kpy=1e6:1e7", "--target", "hopf_speed=80"]
    said = []
    for study in (sweep, calibration):
        assert main([*study, *bogie]) == 2
        said.append(capsys.readouterr().err)
    assert said[0] == said[1] and said[0].startswith(f"bogie: error: {bogie[0]}"), said


def test_continue_from_a_simulated_attractor(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "s.json"
    assert (
        main(
            [
                "continue",
                "--from-speed",
                "95",
                "--toward",
                "down",
                "--max-points",
                "4",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    branch = json.loads(out.read_text())["branch_periodic"]
    speeds = [p["value"] for p in branch]
    assert speeds[0] == 95.0 and speeds == sorted(speeds, reverse=True) and branch[0]["stable"]
    assert main(["continue", "--from-speed", "125", "--max-points", "4", "--quiet"]) == 2
    assert "not periodic" in capsys.readouterr().err


def test_continue_switch_is_validated(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["continue", "--preset", "reference", "--from-hopf", "--switch", "sideways"])
    assert exit_info.value.code == 2
    assert "invalid choice: 'sideways'" in capsys.readouterr().err
    # Asked for the asymmetric branches where the symmetric one has no D: a clear error.
    assert (
        main(
            [
                "continue",
                "--preset",
                "reference",
                "--from-hopf",
                "--switch",
                "D",
                "--v-max",
                "86",
                "--max-points",
                "40",
                "--quiet",
            ]
        )
        == 2
    )
    assert "switch D: no symmetry-breaking point D on the 40 points computed in [40, 86] m/s" in (
        capsys.readouterr().err
    )


def test_sweep_refinement(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.json"
    command = [
        "sweep",
        "--preset",
        "reference",
        "--from",
        "84",
        "--to",
        "88",
        "--step",
        "2",
        "--transient",
        "1",
        "--record",
        "2",
        "--refine",
        "0.25",
        "--quiet",
        "--out",
        str(out),
    ]
    assert main(command) == 0
    data = json.loads(out.read_text())
    refined = [r for r in data["records"] if r["refined"]]
    assert refined and all(84.0 < r["speed"] < 88.0 for r in refined)
    # Every change of the classification is located to the width (amplitude jumps within one
    # label are transitions too, but the refinement does not bisect them).
    label = {r["speed"]: r["classification"]["label"] for r in data["records"]}
    changes = [t for t in data["transitions"] if label[t["before"]] != label[t["after"]]]
    assert changes and all(t["after"] - t["before"] <= 0.25 for t in changes)
    assert (
        main(
            [
                "sweep",
                "--preset",
                "reference",
                "--from",
                "84",
                "--to",
                "88",
                "--step",
                "2",
                "--refine",
                "1e-16",
            ]
        )
        == 2
    )
    assert "refine must be finite and at least" in capsys.readouterr().err


# The bogie's parameters from the dashboard editor's "Export JSON" ({name, description,
# values}: the preset it was edited from and every value, tests/frontend/test_editor.py) and
# from a running service's user presets (--server URL --preset NAME).


def cli_request(*argv: str) -> Any:
    """The options ``bogie ARGV`` runs with (bogie.cli.request: the one reading)."""
    args = build_parser().parse_args(list(argv))
    return request(args.study, args)


def exported(name: str, params: Any) -> dict[str, Any]:
    """A parameter set as the editor exports it: the preset's name, its description, and
    every value as the page edited it (GET /presets/NAME's values, booleans as booleans)."""
    return {"name": name, "description": "edited", "values": params.model_dump()}


SIMULATE = ["simulate", "--speed", "100", "--t-end", "0.1", "--sample-rate", "0"]


def test_an_exported_parameter_set_is_read_as_the_page_sends_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    edited = presets.get(presets.DEFAULT).replace(eta=0.008, csy=25000.0, spin_preload=True)
    path = tmp_path / f"{presets.DEFAULT}-parameters.json"
    path.write_text(json.dumps(exported(presets.DEFAULT, edited)))
    data = run_json(capsys, *SIMULATE, "--params", str(path), "--json")
    assert data["params"] == edited.model_dump()
    # The request the page's form sends after those edits: the preset and what differs.
    spec = cli_request(*SIMULATE, "--params", str(path)).params
    changed = {"eta": 0.008, "csy": 25000.0, "spin_preload": 1}
    assert spec == ParamsSpec(preset=presets.DEFAULT, overrides=changed)
    # A user preset's export: its name and its values, as the service puts them in a job.
    path.write_text(json.dumps(exported("softer", edited)))
    spec = cli_request(*SIMULATE, "--params", str(path)).params
    assert spec == ParamsSpec(preset="softer", values=edited) and spec.build() == edited
    # With --preset the values replace that preset's (as the editor imports a file).
    spec = cli_request(*SIMULATE, "--preset", "reference", "--params", str(path)).params
    assert spec.preset == "reference" and spec.build() == edited
    # Values only, or some of them: replacing the preset's, as before.
    path.write_text(json.dumps({"values": {"mu": 0.3}}))
    assert cli_request(*SIMULATE, "--params", str(path)).params.overrides == {"mu": 0.3}


@pytest.mark.parametrize(
    ("document", "message"),
    [
        (
            exported("gao2012", presets.get("gao2012")) | {"values": {"kpy": "abc"}},
            ": values.kpy: Input should be a valid number, unable to parse string as a number "
            "(allowed: >= 0 and <= 1e+10 [N/m]); got 'abc'",
        ),
        ({"kpy": "abc"}, ": kpy: Input should be a valid number"),
        (
            {"values": {"mw": -3}},
            ": values.mw: Input should be greater than 0 (allowed: > 0 and <= 100000 [kg]); got -3",
        ),
        (
            {"name": "softer", "values": presets.get("gao2012").model_dump() | {"mw": -3}},
            ": values.mw: Input should be greater than 0",
        ),
        ({"name": "softer", "values": {"mu": 0.3}}, ": values.mw: Field required"),
        ({"name": "two words", "values": {"mu": 0.3}}, ": name: String should match pattern"),
        ({"name": "gao2012", "values": {"m_w": 1}}, "unknown parameters ['m_w']"),
        ({"values": [1, 2]}, ": values: must be an object of parameter values"),
        ([1, 2], ": must hold a JSON object"),
    ],
)
def test_a_bad_parameter_file_names_the_field_and_exits_2(
    document: Any, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "set.json"
    path.write_text(json.dumps(document))
    assert main([*SIMULATE, "--params", str(path)]) == 2
    said = capsys.readouterr().err
    assert said.startswith(f"bogie: error: --params {path}") and message in said, said


def test_a_parameter_set_given_as_the_request_says_where_it_belongs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "set.json"
    path.write_text(json.dumps(exported("gao2012", presets.get("gao2012"))))
    assert main([*SIMULATE, "--spec", str(path)]) == 2
    assert "holds a parameter set" in capsys.readouterr().err
    assert main([*SIMULATE, "--server", "http://127.0.0.1:9"]) == 2
    assert "give its --preset NAME" in capsys.readouterr().err
    assert main([*SIMULATE, "--preset", "softer"]) == 2
    assert "unknown preset 'softer'" in capsys.readouterr().err


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    live = LiveServer(tmp_path_factory.mktemp("cli") / "jobs.sqlite", workers=1).start()
    yield live
    live.stop()


def test_a_user_preset_of_a_running_service_is_read_by_name(
    service: LiveServer, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("BOGIE_TOKEN", raising=False)
    softer = presets.get("reference").replace(kpy=2.5e6, mu=0.3)
    body = {"name": "softer", "values": softer.model_dump()}
    saved = httpx2.post(f"{service.url}/api/v1/presets", json=body, timeout=10)
    assert saved.status_code == 201
    server = ["--server", service.url, "--preset", "softer"]
    data = run_json(capsys, *SIMULATE, *server, "--json")
    assert data["params"] == softer.model_dump()
    # The request a job of the service gets for that preset: its name and its values.
    assert cli_request(*SIMULATE, *server).params == ParamsSpec(preset="softer", values=softer)
    # A parameter file on top: its values replace the preset's.
    path = Path(service.database).with_name("mu.json")
    path.write_text(json.dumps({"mu": 0.2}))
    spec = cli_request(*SIMULATE, *server, "--params", str(path)).params
    assert spec.build() == softer.replace(mu=0.2)
    # A shipped preset through the service: the same as here.
    shipped = cli_request(*SIMULATE, "--server", service.url, "--preset", "reference").params
    assert shipped == ParamsSpec(preset="reference")
    # No such preset there, no service there: exit 2, saying so.
    assert main([*SIMULATE, "--server", service.url, "--preset", "harder"]) == 2
    said = capsys.readouterr().err
    assert f"--server {service.url} --preset harder: GET " in said and "404" in said
    assert "unknown preset 'harder'" in said
    assert main([*SIMULATE, "--server", "http://127.0.0.1:9", "--preset", "softer"]) == 2
    assert "no answer from the service at http://127.0.0.1:9" in capsys.readouterr().err


def test_a_closed_service_gives_its_user_presets_with_the_token(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    token = "a-cli-token-of-sixteen-or-more-characters"
    live = LiveServer(tmp_path / "jobs.sqlite", workers=1, BOGIE_TOKEN=token).start()
    try:
        values = presets.get("gao2012").replace(mu=0.25)
        body = {"name": "mine", "values": values.model_dump()}
        headers = {"authorization": f"Bearer {token}"}
        saved = httpx2.post(f"{live.url}/api/v1/presets", json=body, headers=headers, timeout=10)
        assert saved.status_code == 201
        server = ["--server", live.url, "--preset", "mine"]
        monkeypatch.delenv("BOGIE_TOKEN", raising=False)
        assert main([*SIMULATE, *server]) == 2
        assert "401" in capsys.readouterr().err
        monkeypatch.setenv("BOGIE_TOKEN", token)
        assert run_json(capsys, *SIMULATE, *server, "--json")["params"] == values.model_dump()
    finally:
        live.stop()
