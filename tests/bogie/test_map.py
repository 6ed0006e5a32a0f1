"""Critical-speed maps: known answers (the flange stiffness k0 acts only beyond the flange
clearance, so the linear critical speed V_A does not depend on it while the nonlinear one V_C
does), what changes between neighbouring values, the same records on one process or two, and
bad input named."""

from __future__ import annotations

import json
from contextlib import closing
from typing import Any

import pytest
from pydantic import ValidationError

from bogie.cli import main
from bogie.dynamics.executors import ProcessExecutor, SerialExecutor
from bogie.model import presets
from bogie.studies import registry
from bogie.studies.calibrate import model_quantities
from bogie.studies.map import (
    MapOptions,
    critical_speed_map,
    hopf_curve,
    map_changes,
    map_point,
    unit_of,
    with_value,
)
from bogie.studies.stationary import StationaryOptions, hopf_point

K0 = {"parameter": "k0", "start": 0.73e7, "stop": 14.6e7, "count": 3}


def options(**given: Any) -> MapOptions:
    return MapOptions.model_validate({**K0, **given})


def test_the_linear_critical_speed_does_not_depend_on_the_flange_and_the_nonlinear_does() -> None:
    """On gao2012, from a twentieth of the printed k0 to the printed one."""
    found = options(curves=["hopf", "fold"])
    points = critical_speed_map(found.params.build(), found)
    assert [p["value"] for p in points] == pytest.approx([0.73e7, 7.665e7, 14.6e7])
    hopf = [p["hopf_speed"] for p in points]
    assert max(hopf) - min(hopf) < 1e-9 * hopf[0]  # (the same linearisation at the centre)
    folds = [p["fold_speed"] for p in points]
    assert folds == sorted(folds) and folds[-1] - folds[0] > 0.5  # (a stiffer flange: later C)
    # Each point is the calibration's measure of that bogie.
    last = presets.get("gao2012").replace(k0=14.6e7)
    assert points[-1]["fold_speed"] == model_quantities(last, ["fold_speed"])["fold_speed"]
    assert all(p["unreached"] == {} and "branch_point_speed" not in p for p in points)


def test_each_later_grazing_of_the_branch_from_a_is_continued_as_a_curve_of_its_own() -> None:
    """gao2012 along k0 from half the printed value to the printed one, three strikes asked:
    at half the flange stiffness the branch from A grazes twice below 140 m/s (wheelset 1's
    flange, then wheelset 2's), so G and G2 are continued to the last value, each of its one
    strike, and G3 is said to be missing at the first; at the printed k0, G2 is the grazing of
    wheelset 2's flange that the branch from A meets there (within 1e-3 m/s: much closer)."""
    from bogie.dynamics.events import GRAZING
    from bogie.studies.branches import strike_name
    from bogie.studies.continuation import ContinuationOptions, periodic_branch_from_hopf

    found = options(start=7.3e7, count=2, curves=["grazing"], strikes=3, curve_points=3)
    study = registry.get("map")
    document = study.document(found, list(study.run(found)))
    ends = [(e["order"], e["reason"]) for e in document["curve_ends"]]
    assert ends[:2] == [(1, "reached the last value"), (2, "reached the last value")]
    assert ends[2][0] == 3 and ends[2][1].startswith("none at k0 = 7.3e+07")
    curves = {
        order: [p for p in document["grazing_curve"] if p["order"] == order] for order in (1, 2)
    }
    assert [p["value"] for p in curves[2]] == pytest.approx(found.curve_values())
    strikes = [{p["strike"] for p in curves[order]} for order in (1, 2)]
    assert strikes == [
        {"flange of wheelset 1 (yw1^2 - eta^2), strike 1, side +"},
        {"flange of wheelset 2 (yw2^2 - eta^2), strike 1, side -"},
    ]
    second = curves[2][-1]
    printed = presets.get("gao2012")
    branch = periodic_branch_from_hopf(printed, ContinuationOptions(v_max=100.0))
    grazing = next(
        p
        for p in branch
        if p.special is not None
        and p.special.kind == GRAZING
        and strike_name(p.special.as_dict()) == second["strike"]
    )
    assert second["value"] == printed.k0
    assert second["speed"] == pytest.approx(grazing.value, abs=1e-3)
    assert study.figure is not None
    names = [t.name for t in study.figure(document).data if t.mode == "lines"]
    assert names == ["V_G (continued)", "V_G2 (continued)"]


def test_a_special_point_the_model_lacks_is_said_so_and_the_rest_kept() -> None:
    """The soft flange of a twentieth of the printed k0 on gao2012: no D below 140 m/s (the stable
    symmetric cycles go on), where the printed k0 has D at 125.04 m/s."""
    found = options(start=0.73e7, stop=14.6e7, count=2, curves=["hopf", "branch_point"])
    soft, printed = critical_speed_map(found.params.build(), found)
    assert (
        soft["branch_point_speed"] is None
        and "do not end below 140" in (soft["unreached"]["branch_point"])
    )
    assert soft["hopf_speed"] == pytest.approx(90.0649, abs=1e-4)
    assert printed["branch_point_speed"] == pytest.approx(125.0413, abs=1e-4)
    changes = map_changes([soft, printed])
    assert [(c["kind"], c["curve"], c["between"]) for c in changes] == [
        ("appears", "branch_point", [0.73e7, 14.6e7])
    ]


def test_the_continued_curves_of_c_d_and_g_are_the_grids_points_at_its_values() -> None:
    """C, D and G over k0 from half the printed value to the printed one (gao2012): at each of
    the grid's 5 values the continued curves (each point from the last one's orbit) are the
    points the branch from the Hopf point finds there, within 1e-3 m/s (much closer: both are
    the same locator's); between them the curves are monotone like the grid's. G, where the
    cycles first touch the flange, does not depend on the flange's stiffness (it acts only
    beyond the contact); C lies below G and closes on it as the flange stiffens (toward a
    rigid stop's grazing fold)."""
    found = options(
        start=7.3e7, count=5, curves=["fold", "branch_point", "grazing"], curve_points=9
    )
    records = list(registry.get("map").run(found))
    document = registry.get("map").document(found, records)
    assert [e["reason"] for e in document["curve_ends"]] == ["reached the last value"] * 3
    grid = {p["value"]: p for p in document["points"]}
    for curve, key in (
        ("fold_curve", "fold_speed"),
        ("branch_point_curve", "branch_point_speed"),
        ("grazing_curve", "grazing_speed"),
    ):
        continued = document[curve]
        assert [p["value"] for p in continued] == pytest.approx(found.curve_values())
        on_grid = [p for p in continued if p["value"] in grid]
        assert len(on_grid) == 5
        for point in on_grid:
            assert point["speed"] == pytest.approx(grid[point["value"]][key], abs=1e-3)
        speeds = [p["speed"] for p in continued]
        if curve != "grazing_curve":  # (G stands still: below)
            assert speeds == sorted(speeds, reverse=curve == "branch_point_curve")
    assert document["fold_curve"][0]["kind"] == "fold"
    assert {p["kind"] for p in document["branch_point_curve"]} == {"symmetry_breaking"}
    grazing = document["grazing_curve"]
    assert {p["strike"] for p in grazing} == {
        "flange of wheelset 1 (yw1^2 - eta^2), strike 1, side +"
    }
    speeds = [p["speed"] for p in grazing]
    assert max(speeds) - min(speeds) < 1e-6  # (the locator's tolerance; C moves by 7 mm/s)
    assert document["curve_grazings"] == [] and document["cusps"] == []  # (C's orbit touches)
    # (no other multiplier of C's, D's or G's cycle crosses the circle, and none turns back)
    assert document["curve_crossings"] == [] and document["curve_turns"] == []
    gaps = [g["speed"] - c["speed"] for g, c in zip(grazing, document["fold_curve"], strict=True)]
    assert all(gap > 0 for gap in gaps) and gaps == sorted(gaps, reverse=True)


def test_without_c_a_map_point_says_d_is_not_there_either_and_keeps_v_a() -> None:
    """gao2012 at a conicity of 0.3: its Hopf point at 63.6 m/s, its fold of cycles below the
    40 m/s searched, and D (measured on the branch past C) unreached for that reason."""
    bogie = presets.get("gao2012")
    point = map_point(bogie, "lam", 0.3, ["hopf", "fold", "branch_point"], 40.0, 140.0)
    assert point["hopf_speed"] == pytest.approx(63.58, abs=0.01)
    assert point["fold_speed"] is None and "no fold of cycles C" in point["unreached"]["fold"]
    assert point["unreached"]["branch_point"].startswith("no V_C to go on from")
    alone = map_point(bogie, "lam", 0.3, ["branch_point"], 40.0, 140.0)
    assert alone["unreached"] == {"branch_point": point["unreached"]["branch_point"]}


def test_a_change_of_the_hopf_type_brackets_a_generalised_hopf_point() -> None:
    point = {"hopf_speed": 90.0, "fold_speed": 80.0}
    points = [
        {**point, "value": 3.0, "hopf_type": "supercritical", "fold_speed": None},
        {**point, "value": 1.0, "hopf_type": "subcritical"},
        {**point, "value": 2.0, "hopf_type": "subcritical"},
    ]
    assert map_changes(points) == [
        {
            "kind": "generalised_hopf",
            "curve": "hopf",
            "between": [2.0, 3.0],
            "before": "subcritical",
            "after": "supercritical",
        },
        {
            "kind": "disappears",
            "curve": "fold",
            "between": [2.0, 3.0],
            "before": 80.0,
            "after": None,
        },
    ]


@pytest.mark.slow
def test_the_records_are_the_same_on_one_process_or_two() -> None:
    study = registry.get("map")
    found = options(start=7.3e7, count=4, curves=["hopf", "fold"], curve_points=7)
    alone = list(study.run(found, SerialExecutor()))
    with closing(ProcessExecutor(2)) as pool:
        shared = list(study.run(found, pool))
    assert shared == alone
    # Resumed after any number of stored records: the others, as a whole run makes them.
    for cut in (2, len(alone) - 3):
        with closing(ProcessExecutor(2)) as pool:
            assert list(study.run(found, pool, alone[:cut])) == alone[cut:]


@pytest.mark.parametrize(
    ("given", "named"),
    [
        ({"parameter": "spin_preload"}, "parameter"),
        ({"start": 1.0e7, "stop": 1.0e7}, "start and stop must differ"),
        ({"start": -1.0}, "k0 = -1 is not allowed"),
        ({"curves": ["hopf", "hopf"]}, "each curve once"),
        ({"count": 1}, "count"),
        ({"strikes": 2}, "strikes = 2 follows grazing curves: add grazing to the curves"),
        ({"strikes": 9, "curves": ["grazing"]}, "strikes"),
    ],
)
def test_bad_input_is_refused_naming_it(given: dict[str, Any], named: str) -> None:
    with pytest.raises(ValidationError, match=named):
        options(**given)


def test_the_command_line_refuses_bad_input_with_exit_status_2(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["map", "--parameter", "k0", "--start", "-1", "--stop", "1e7", "--quiet"]
    assert main(argv) == 2
    assert "k0 = -1 is not allowed" in capsys.readouterr().err
    # A rule over several options is said in its own words (no flag to name).
    argv = ["map", "--parameter", "k0", "--start", "1e7", "--stop", "2e7", "--strikes", "2"]
    assert main(argv) == 2
    said = capsys.readouterr().err.strip()
    assert said.endswith(
        "bogie: error: strikes = 2 follows grazing curves: add grazing to the curves"
    )


def test_the_command_line_maps_the_hopf_point_alone_and_its_speed_ignores_the_friction(
    tmp_path: Any, capsys: pytest.CaptureFixture[str]
) -> None:
    """gao2012 has no spin preload: the creep forces' linear part, all the Hopf point sees,
    does not depend on the friction coefficient, which bounds them only where they saturate."""
    out = tmp_path / "map.json"
    argv = ["map", "--parameter", "mu", "--start", "0.05", "--stop", "0.6", "--count", "3"]
    assert main([*argv, "--curves", "hopf", "--out", str(out), "--quiet"]) == 0
    document = json.loads(out.read_text())
    speeds = [p["hopf_speed"] for p in document["points"]]
    assert max(speeds) - min(speeds) < 1e-9 * speeds[0]
    assert all(set(p) >= {"hopf_type", "hopf_frequency"} for p in document["points"])
    assert "fold_speed" not in document["points"][0]


def test_the_continued_hopf_curve_is_the_hopf_point_at_each_of_its_values() -> None:
    """The reference bogie's Hopf curve in kpy, 2e6 to 2e7 N/m: continued across 1.2142e7 N/m,
    where a stable pair takes the critical pair's frequency (followed by place, not by
    frequency), to the range's edge; at each of its points the Hopf point located in the
    speed alone is there."""
    found = options(params={"preset": "reference"}, parameter="kpy", start=2e6, stop=2e7)
    params = found.params.build()
    records = list(hopf_curve(params, found))
    curve = [r for r in records if r["type"] == "hopf_curve"]
    assert records[-1] == {
        "type": "hopf_curve_end",
        "parameter": "kpy",
        "reason": "left the range of the second parameter",
        "points": len(curve),
    }
    assert curve[0]["value"] == 2e6 and curve[-1]["value"] == pytest.approx(2e7, rel=1e-12)
    speeds = [r["hopf_speed"] for r in curve]
    assert speeds == sorted(speeds, reverse=True)  # (a stiffer primary lateral spring here)
    for record in curve[:: max(1, len(curve) // 4)]:
        alone = hopf_point(params.replace(kpy=record["value"]), StationaryOptions())
        assert alone.value == pytest.approx(record["hopf_speed"], abs=1e-6)
        assert alone.frequency_hz == pytest.approx(record["hopf_frequency"], rel=1e-7)
    assert {r["hopf_type"] for r in curve} == {"supercritical"}


def test_the_cone_moves_the_conicity_the_contact_angle_and_the_roll_parameter_together() -> None:
    """gao2012's profile is a cone (lam = delta0 = sigma = 0.056): the group "cone" sets all
    three. Its Hopf curve from 0.05 to 0.07 is the Hopf point of that bogie at each of its
    values, and at 0.056 it is gao2012's own."""
    gao = presets.get("gao2012")
    cone = with_value(gao, "cone", 0.07)
    assert (cone.lam, cone.delta0, cone.sigma) == pytest.approx((0.07, 0.07, 0.07), rel=1e-12)
    assert unit_of("cone") == unit_of("lam")
    found = options(parameter="cone", start=0.05, stop=0.07, curve_points=20)
    records = list(hopf_curve(found.params.build(), found))
    curve = [r for r in records if r["type"] == "hopf_curve"]
    assert records[-1]["reason"] == "left the range of the second parameter"
    assert len(curve) >= 20
    for record in curve[:: max(1, len(curve) // 4)]:
        alone = hopf_point(with_value(gao, "cone", record["value"]), StationaryOptions())
        assert alone.value == pytest.approx(record["hopf_speed"], abs=1e-6)
    own = hopf_point(gao, StationaryOptions())
    point = map_point(gao, "cone", 0.056, ["hopf"], 40.0, 140.0)
    assert point["hopf_speed"] == pytest.approx(own.value, abs=1e-9)


def test_a_type_change_where_another_pair_crosses_first_is_not_called_gh() -> None:
    """gao2012 along kpy from 8e5 to 9e5 N/m, up to 400 m/s: A is supercritical at 6.1 Hz at
    the first value and subcritical at 4.3 Hz at the second, another mode's. The continued
    Hopf curve (the 6.1 Hz pair's) meets that mode at a double Hopf point, has no GH, and its
    type is tested on its own pair past it (the small cycle was started on the rightmost pair,
    and failed)."""
    found = options(parameter="kpy", start=8e5, stop=9e5, count=2, curves=["hopf"], v_max=400.0)
    found = found.model_copy(update={"curve_points": 20})
    study = registry.get("map")
    document = study.document(found, list(study.run(found)))
    low, high = document["points"]
    assert (low["hopf_type"], high["hopf_type"]) == ("supercritical", "subcritical")
    assert low["hopf_frequency"] == pytest.approx(6.11, abs=0.01)
    assert high["hopf_frequency"] == pytest.approx(4.27, abs=0.01)
    (crossing,) = document["double_hopf"]
    assert crossing["kind"] == "double_hopf" and 8e5 < crossing["value"] < 9e5
    assert crossing["precision"] < 1e-3 * (9e5 - 8e5)
    assert document["generalised_hopf"] == []
    assert document["hopf_curve_end"]["reason"] == "left the range of the second parameter"
    assert {p["hopf_type"] for p in document["hopf_curve"]} == {"supercritical"}
    assert [c["kind"] for c in document["changes"]] == ["critical_pair"]
    # The other pair's frequency there is the one the grid finds first just beyond it.
    beyond = map_point(
        presets.get("gao2012"), "kpy", crossing["value"] * 1.0001, ["hopf"], 40.0, 400.0
    )
    assert beyond["hopf_frequency"] == pytest.approx(crossing["other_frequency"], rel=0.01)


def test_a_hopf_point_whose_type_test_fails_keeps_its_speed_and_says_why() -> None:
    """gao2012 at kpy = 8.235e5 N/m, just past that double Hopf point: A at 210.92 m/s, the
    other pair barely damped; the small cycle the type test needs is not found."""
    point = map_point(presets.get("gao2012"), "kpy", 8.235e5, ["hopf", "fold"], 40.0, 400.0)
    assert point["hopf_speed"] == pytest.approx(210.923, abs=1e-3)
    assert point["hopf_type"] is None
    assert point["hopf_type_failure"].startswith("the type test of A failed: Newton")
    assert "hopf" not in point["unreached"]


def test_a_multiplier_crossing_on_a_curve_is_named_as_the_field_names_it() -> None:
    """A curve_crossing record (a fold of symmetric cycles whose half-period multiplier passes
    -1: the curves of C and D meet) is a valid record, said as a fold-pitchfork in its note,
    the summary and the figure, and filed in the document's curve_crossings."""
    from pydantic import TypeAdapter

    from bogie.studies.map.format import MapDocument, MapRecord

    crossing = {
        "type": "curve_crossing",
        "kind": "fold_symmetry_breaking",
        "curve": "fold",
        "parameter": "k0",
        "unit": "N/m",
        "value": 1.2e8,
        "speed": 74.5,
        "multiplier": [-1.0, 0.0],
        "precision": 1e-3,
    }
    TypeAdapter(MapRecord).validate_python(crossing)
    study = registry.get("map")
    assert study.note is not None and study.note(crossing).startswith("fold-pitchfork point")
    found = options()
    document = study.document(found, [crossing])
    MapDocument.model_validate(document)
    assert document["curve_crossings"] == [crossing]
    assert "a fold-pitchfork point at 1.2e+08 (V 74.500000 m/s)" in study.summary(document)
    assert study.figure is not None
    (marked,) = [t for t in study.figure(document).data if t.name == "another multiplier crosses"]
    assert list(marked.text) == ["fold-pitchfork"]


def test_the_curve_of_d_turns_back_where_the_unstable_stretch_between_two_pitchforks_closes() -> (
    None
):
    """gao2012 along lam: at lam = 0.0545 the symmetric cycles of the branch from A lose their
    symmetry at 85.13 m/s and regain it at 85.44 m/s (two pitchforks), and the stretch between
    them closes as lam rises. The curve of D from 0.053 to 0.0555 turns back there (near
    0.0548) and goes on from the upper pitchfork back to 0.053: at 0.0545 its two points are
    the branch's two pitchforks (within 1e-3 m/s: much closer, one locator)."""
    from bogie.dynamics.events import SYMMETRY_BREAKING
    from bogie.dynamics.periodic import follow_branch
    from bogie.studies.continuation import ContinuationOptions, branch_settings, start_from_hopf
    from bogie.studies.simulate import SECTIONS

    found = options(parameter="lam", start=0.053, stop=0.0555, count=2, curves=["branch_point"])
    found = found.model_copy(update={"curve_points": 6})
    document = registry.get("map").document(found, list(registry.get("map").run(found)))
    (turn,) = document["curve_turns"]
    assert 0.0546 < turn["value"] < 0.0550 and turn["precision"] < 2e-4
    assert 85.13 < turn["speed"] < 85.44
    (end,) = document["curve_ends"]
    assert end["reason"].startswith("turned back at lam = 0.054")
    assert end["reason"].endswith("then reached the last value")
    at = [p["speed"] for p in document["branch_point_curve"] if p["value"] == pytest.approx(0.0545)]
    settings = branch_settings(ContinuationOptions(v_min=40.0, v_max=140.0))
    params = with_value(presets.get("gao2012"), "lam", 0.0545)
    start = start_from_hopf(params, ContinuationOptions(v_min=40.0, v_max=140.0), settings=settings)
    pitchforks = []
    for point in follow_branch(start, settings, section=SECTIONS):
        if point.special is not None and point.special.kind == SYMMETRY_BREAKING:
            pitchforks.append(point.value)
        if len(pitchforks) == 2:
            break
    assert sorted(at) == pytest.approx(pitchforks, abs=1e-3)
    assert pitchforks == pytest.approx([85.13, 85.44], abs=0.01)
    speeds = [p["speed"] for p in document["branch_point_curve"]]
    assert speeds == sorted(speeds)  # (up to the turn and past it: V_D rises along the curve)
