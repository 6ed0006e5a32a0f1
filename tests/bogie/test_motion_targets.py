"""Calibration targets of the motion above D: from the motion (bogie.studies.motion_targets:
the attractor a path reaches, the end of a hysteresis, Lyapunov exponents) and from the
continuation (the curvature of the pitchfork D and its criticality); each against a known
answer, and bad input named in the request, the CLI (exit 2) and the API (422)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError

from bogie.errors import InputError
from bogie.model import presets
from bogie.studies.calibrate import (
    CRITICALITY_MARGIN,
    CalibrationOptions,
    Problem,
    Target,
    Unknown,
    UnreachableError,
    model_quantities,
    motion_quantities,
)
from bogie.studies.motion_targets import AttractorClass
from bogie.studies.stationary import stationary_branch

QUICK = {"dv": 0.5, "transient": 5.0, "record": 5.0}
TWO_STARTS = [{"yw1": 0.001}, {"yw1": -0.0005, "yt": 0.001}]


def request(*targets: dict[str, Any], **settings: Any) -> dict[str, Any]:
    return {
        "params": {"preset": "reference"},
        "unknowns": [{"name": "kpy", "low": 1e6, "high": 1e7}],
        "targets": list(targets),
        **settings,
    }


BAD = [
    (
        {
            "quantity": "attractor",
            "value": "quasi-periodic",
            "speed": 95.0,
            "protocol": {"start": 94.0},
        },
        "unknown attractor class 'quasi-periodic'",
    ),
    (
        {"quantity": "attractor", "value": "stationary", "speed": 95.0},
        "an attractor target needs protocol.start",
    ),
    (
        {
            "quantity": "lyapunov",
            "value": 0.25,
            "speed": 95.0,
            "protocol": {"starts": [{"yw1": 0.012}]},
        },
        "a lyapunov target needs at least two initial states in protocol.starts",
    ),
    (
        {"quantity": "lyapunov", "value": 0.25, "speed": 150.0, "protocol": {"starts": TWO_STARTS}},
        "the speed of the target lyapunov1@150, 150 m/s, is outside the calibration's speeds "
        "[40, 140]",
    ),
    (
        {
            "quantity": "attractor",
            "value": "stationary",
            "speed": 95.0,
            "protocol": {"start": 30.0},
        },
        "the protocol.start of the target attractor@95_up, 30 m/s, is outside",
    ),
    (
        {
            "quantity": "hysteresis_end",
            "value": 124.4,
            "speed": 126.0,
            "protocol": {"start": 126.0},
        },
        "the protocol of a hysteresis_end target takes dv, width",
    ),
    (
        {"quantity": "hopf_speed", "value": 84.9, "protocol": {"start": 80.0}},
        "only attractor, hysteresis_end, irregular_end, lyapunov take a protocol",
    ),
    (
        {"quantity": "irregular_end", "value": 124.4},
        "irregular_end needs the speed where its down path starts",
    ),
    (
        {
            "quantity": "lyapunov",
            "value": 0.25,
            "speed": 95.0,
            "protocol": {"starts": TWO_STARTS, "exponent": 0},
        },
        "lyapunov protocol: exponent must be an integer in [1, 14]",
    ),
]


@pytest.mark.parametrize(("target", "message"), BAD)
def test_a_bad_motion_target_is_named(target: dict[str, Any], message: str) -> None:
    with pytest.raises(ValidationError) as raised:
        CalibrationOptions.model_validate(request(target))
    assert message in str(raised.value)


def test_a_bad_motion_target_is_exit_2_in_the_cli_and_422_in_the_api(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from fastapi.testclient import TestClient

    from app.jobs.store import InMemoryJobStore
    from app.main import create_app
    from app.settings import load_settings
    from bogie.cli import main
    from bogie.dynamics.executors import SerialExecutor
    from tests.app.conftest import BASE_URL

    target, message = BAD[2]
    spec = tmp_path / "calibration.json"
    spec.write_text(json.dumps(request(target)))
    assert main(["calibrate", "--spec", str(spec)]) == 2
    assert message in capsys.readouterr().err
    app = create_app(load_settings(workers=1), store=InMemoryJobStore(), executor=SerialExecutor())
    with TestClient(app, base_url=BASE_URL) as client:
        answer = client.post("/api/v1/jobs", json={"kind": "calibration", **request(target)})
        assert answer.status_code == 422
        assert message in json.dumps(answer.json())
        assert client.get("/api/v1/jobs").json()["jobs"] == []  # nothing stored


def test_an_attractor_class_names_kind_symmetry_and_period() -> None:
    asked = AttractorClass.parse("symmetric periodic 3")
    assert (asked.kind, asked.symmetric, asked.period) == ("periodic", True, 3)
    assert asked.mismatch(AttractorClass.parse("symmetric periodic 3")) == 0.0
    assert asked.mismatch(AttractorClass.parse("symmetric periodic 1")) == pytest.approx(1 / 3)
    assert asked.mismatch(AttractorClass.parse("asymmetric irregular")) == 1.0
    assert AttractorClass.parse("stationary").mismatch(AttractorClass.parse("stationary")) == 0


def test_the_attractor_target_is_the_motion_the_path_reaches() -> None:
    """Below the Hopf point (84.93 m/s) the reference bogie's stationary solution is stable:
    a path from a small disturbance reaches it. A path from 12 mm reaches the hunting cycle,
    the motion the sweep study classifies on the same path."""
    from bogie.studies.sweep import SweepOptions, sweep

    params = presets.get("reference")
    small = Target(
        "attractor",
        "stationary",
        speed=80.0,
        protocol={"start": 79.0, **QUICK, "disturbance": {"yw1": 0.0005}},
    )
    hunting = Target(
        "attractor", "symmetric periodic 1", speed=95.0, protocol={"start": 94.0, **QUICK}
    )
    found = motion_quantities(params, [small, hunting])
    assert found == {"attractor@80_up": "stationary", "attractor@95_up": "symmetric periodic 1"}
    records = list(
        sweep(
            params,
            SweepOptions(
                v_start=94.0,
                v_end=95.0,
                dv=0.5,
                transient=5.0,
                record=5.0,
                disturbance={"yw1": 0.012},
            ),
        )
    )
    assert AttractorClass.of(records[-1].classification).name == found["attractor@95_up"]


def test_the_lyapunov_exponents_at_a_stable_focus_are_its_rightmost_eigenvalues() -> None:
    """At a stable equilibrium the two largest exponents are the real part of its rightmost
    eigenvalue pair (a focus: both), from any small start: the known answer of linear
    theory, here the stationary solution of the reference bogie at 80 m/s."""
    params = presets.get("reference")
    (point,) = stationary_branch(params, 80.0, 80.0, 1.0)
    rightmost = float(np.max(point.eigenvalues.real))
    protocol = {"starts": TWO_STARTS, "transient": 20.0, "duration": 200.0}
    targets = [
        Target("lyapunov", -0.4, speed=80.0, protocol={**protocol, "exponent": k}) for k in (1, 2)
    ]
    found = motion_quantities(params, targets)
    for key in ("lyapunov1@80", "lyapunov2@80"):
        assert found[key] == pytest.approx(rightmost, abs=0.01)
        assert 0 <= found[f"{key}_spread"] < 1e-6  # (one linear flow: the starts agree)


@pytest.mark.slow
def test_a_supercritical_d_has_no_hysteresis() -> None:
    """The D of gao2012-v1 is a supercritical pitchfork (asymmetric cycles from 125.04 m/s up):
    the down path from 126 m/s turns symmetric where the up path turned asymmetric (both
    located by bisection, the up one by the sweep's refinement, to 5 mm/s), just above the
    continuation's D (by the classifier's symmetry tolerance)."""
    from bogie.studies.sweep import SweepOptions, sweep

    params = presets.get("gao2012-v1")
    target = Target("hysteresis_end", 124.4, speed=126.0, protocol={})
    found = motion_quantities(params, [target])
    end, precision = found["hysteresis_end@126"], found["hysteresis_end@126_precision"]
    assert precision <= 0.005 / 2
    up = list(
        sweep(
            params,
            SweepOptions(
                v_start=124.5,
                v_end=126.0,
                dv=0.1,
                transient=30.0,
                record=30.0,
                refine=0.005,
                disturbance={"yw1": 0.012},
            ),
        )
    )
    path = sorted(up, key=lambda r: r.value)
    turned = next(r.value for r in path if r.classification.symmetric is False)
    before = max(r.value for r in path if r.value < turned)
    assert before - 0.005 <= end <= turned + 0.005
    assert 125.04 <= end <= 125.15


def test_the_criticality_of_d_is_a_one_sided_constraint_on_its_curvature() -> None:
    params = presets.get("gao2012-v1")
    targets = (
        Target("branch_point_criticality", "subcritical", weight=2.0),
        Target("branch_point_criticality", "supercritical"),
    )
    with pytest.raises(InputError, match="branch_point_criticality is one of"):
        Target("branch_point_criticality", "pitchfork")
    for curvature, residuals in (
        (0.3, [2.0 * (CRITICALITY_MARGIN + 0.3) / CRITICALITY_MARGIN, 0.0]),
        (-0.005, [2.0 * 0.5, 1.5]),
    ):
        for target, expected in zip(targets, residuals, strict=True):
            problem = Problem(
                params, (Unknown("kpy", 1e6, 2e7),), (target,), 40.0, 140.0, 0.0, (0.5,)
            )
            found = {"branch_point_curvature": curvature}
            assert problem.residuals(found, [0.5]) == [pytest.approx(expected)]


@pytest.mark.slow
def test_the_curvature_of_d_predicts_the_asymmetric_cycle_a_simulation_reaches() -> None:
    """The pitchfork's normal form from the continuation's first asymmetric cycles,
    V - V_D = V_D k a**2, against a long simulation 0.46 m/s above D: the mean state over
    whole periods of the attractor reached from 12 mm is as far from its mirror image as
    the normal form says (within 5 %: the next term of the form)."""
    from bogie.model.layout import state
    from bogie.studies.simulate import simulate

    params = presets.get("gao2012-v1")
    found = model_quantities(params, ["branch_point_speed", "branch_point_criticality"])
    assert found["branch_point_criticality"] == "supercritical"
    v_d, k = found["branch_point_speed"], found["branch_point_curvature"]
    assert 0.1 < k < 1.0  # [1/mm^2]
    speed = 125.5
    run = simulate(params, speed, state(yw1=0.012), 400.0, sample_rate=2000.0)
    crossings = run.crossings.t[(run.crossings.section == 1) & (run.crossings.t > 300.0)]
    whole = (run.t >= crossings[0]) & (run.t <= crossings[-1])
    times, states = run.t[whole], run.y[whole]
    mean = np.trapezoid(states, times, axis=0) / (times[-1] - times[0])
    simulated = float(np.linalg.norm(mean)) * 1e3  # [mm] (R = -I: the distance is |mean|)
    assert simulated == pytest.approx(math.sqrt((speed - v_d) / (v_d * k)), rel=0.05)


@pytest.mark.slow
def test_the_asymmetric_window_above_d_ends_where_a_path_leaves_its_cycles() -> None:
    """V_E of gao2012 (the asymmetric cycles born at D lose their stability at a
    Neimark-Sacker point 13.5 m/s above it): an up path through those cycles from 125.5 m/s
    is asymmetric periodic 1 at 0.3 m/s below V_E and no longer 0.3 m/s above it."""
    params = presets.get("gao2012")
    found = model_quantities(params, ["branch_point_speed", "asymmetric_end_speed"])
    v_d, v_e = found["branch_point_speed"], found["asymmetric_end_speed"]
    assert found["branch_point_criticality"] == "supercritical"
    assert v_d + 10.0 < v_e < v_d + 15.0
    below, above = round(v_e - 0.3, 1), round(v_e + 0.3, 1)
    path = {"start": 125.5, "dv": 0.5, "transient": 20.0, "record": 20.0}
    targets = [
        Target("attractor", "asymmetric periodic 1", speed=v, protocol=path) for v in (below, above)
    ]
    motion = motion_quantities(params, targets)
    assert motion[f"attractor@{below:g}_up"] == "asymmetric periodic 1"
    assert motion[f"attractor@{above:g}_up"] != "asymmetric periodic 1"


def test_the_asymmetric_window_ends_at_the_first_loss_of_stability() -> None:
    """V_E is the first special point where the asymmetric cycles turn unstable (a grazing
    that destabilises counts; one they cross stable does not); its target is relative, as
    the other speeds'. (Points planted: the path test above runs the real branch.)"""
    from types import SimpleNamespace as Point

    from bogie.studies.calibrate import _stability_lost

    def special(before: bool, after: bool) -> Point:
        return Point(stable_before=before, stable_after=after)

    branch = [
        Point(value=125.2, special=None),
        Point(value=125.9, special=special(True, True)),  # (a grazing crossed stable)
        Point(value=126.4, special=special(True, False)),
        Point(value=126.5, special=special(False, False)),
    ]
    end = Point(value=125.07)
    assert _stability_lost(end, branch) is branch[2]  # type: ignore[arg-type]
    with pytest.raises(UnreachableError, match="stay stable"):
        _stability_lost(end, branch[:2])  # type: ignore[arg-type]
    target = Target("asymmetric_end_speed", 125.1, weight=2500.0)
    problem = Problem(
        presets.get("gao2012"), (Unknown("kpy", 1e6, 2e7),), (target,), 40.0, 140.0, 0.0, (0.5,)
    )
    residual = problem.residuals({"asymmetric_end_speed": 125.15}, [0.5])
    assert residual == [pytest.approx(2500.0 * 0.05 / 125.1)]


def test_the_asymmetric_window_is_a_one_sided_target_of_its_width() -> None:
    """asymmetric_window is V_E - V_D, computed with V_E (gao2012: 13.5 m/s wide); its target
    is an upper bound (zero residual below it), so that a subcritical D, a window of 0,
    meets it."""
    target = Target("asymmetric_window", 0.05, weight=2.0)
    problem = Problem(
        presets.get("gao2012"), (Unknown("kpy", 1e6, 2e7),), (target,), 40.0, 140.0, 0.0, (0.5,)
    )
    for width, residual in ((0.0, 0.0), (0.04, 0.0), (0.15, 2.0 * 0.1 / 0.05)):
        assert problem.residuals({"asymmetric_window": width}, [0.5]) == [pytest.approx(residual)]


@pytest.mark.slow
def test_the_asymmetric_window_of_gao2012_runs_from_d_to_its_neimark_sacker_point() -> None:
    found = model_quantities(presets.get("gao2012"), ["asymmetric_window"])
    assert found["asymmetric_window"] == pytest.approx(
        found["asymmetric_end_speed"] - found["branch_point_speed"], abs=1e-12
    )
    assert found["asymmetric_end_speed"] == pytest.approx(138.503, abs=0.01)
    assert found["asymmetric_end_speed_kind"] == "neimark_sacker"
    assert found["branch_point_speed"] == pytest.approx(125.041, abs=0.01)


@pytest.mark.slow
def test_the_irregular_end_lies_where_a_down_sweep_turns_regular() -> None:
    """On the fit pushed toward a subcritical D (its record log's last line), a chaotic
    attractor entered at 127 m/s persists on the way down: irregular_end, located by
    bisection, lies between the last irregular and the first regular speed of the down sweep
    over the same path (steps of 1 m/s, 20 s + 20 s per speed)."""
    from bogie.dynamics.classify import IRREGULAR
    from bogie.model.params import BogieParams
    from bogie.studies.sweep import SweepOptions, sweep

    log = Path(__file__).parents[2] / "calibrations/logs/gao2012-subcritical-d-weighted.jsonl"
    params = BogieParams.model_validate(json.loads(log.read_text().splitlines()[-1])["params"])
    times = {"transient": 20.0, "record": 20.0}
    target = Target(
        "irregular_end", 110.0, speed=127.0, protocol={"dv": 1.0, "width": 0.05, **times}
    )
    found = motion_quantities(params, [target], v_min=100.0)
    end, precision = found["irregular_end@127"], found["irregular_end@127_precision"]
    assert 0 < precision <= 0.025
    down = list(
        sweep(
            params,
            SweepOptions(
                v_start=127.0,
                v_end=100.0,
                dv=-1.0,
                direction="down",
                disturbance={"yw1": 0.012},
                **times,
            ),
        )
    )
    first_regular = next(r.value for r in down if r.classification.kind != IRREGULAR)
    assert all(r.classification.kind == IRREGULAR for r in down if r.value > first_regular)
    assert first_regular < 126.0  # (entered above: irregular down to there)
    assert first_regular - precision <= end <= first_regular + 1.0 + precision


@pytest.mark.slow
def test_the_narrowed_bogie_has_its_window_and_the_published_critical_speeds() -> None:
    """The parameter set scripts/narrow_window.py ships: its window above D as the report
    states it (0.223 m/s), with V_A, V_C and V_D within the paper's tolerances (0.05 %,
    0.5 %, 0.5 %) and D still supercritical."""
    from bogie.model.params import BogieParams

    shipped = Path(__file__).parents[2] / "calibrations"
    data = json.loads((shipped / "gao2012-subcritical-d-weighted-window-narrowed.json").read_text())
    params = BogieParams(**data["values"])
    found = model_quantities(params, ["hopf_speed", "fold_speed", "asymmetric_window"])
    assert found["asymmetric_window"] == pytest.approx(0.223, abs=0.002)
    assert f"({found['asymmetric_window']:.3f} m/s)" in data["description"]
    assert found["branch_point_curvature"] > 0
    for key, paper, tolerance in (
        ("hopf_speed", 90.065, 5e-4),
        ("fold_speed", 74.811, 5e-3),
        ("branch_point_speed", 125.03, 5e-3),
    ):
        assert abs(found[key] / paper - 1) <= tolerance, key
