"""The bogie's branch tree as data: labels derived from the special points' fields, JSON records
(strict JSON: no NaN, no numpy scalars), the bogie.continuation document and its table."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bogie import presets
from bogie.dynamics.events import FOLD, GRAZING
from bogie.dynamics.orbits import OrbitPoint, SpecialPoint
from bogie.studies.branches import continuation_document, special_label, tree_records
from bogie.studies.continuation import ContinuationOptions, branch_settings, start_from_hopf
from bogie.studies.stationary import hopf_point, hopf_record

REFERENCE = presets.get("reference")


def _special(kind: str, turn: str | None, before: bool, after: bool) -> SpecialPoint:
    return SpecialPoint(
        kind=kind,
        precision=1e-9,
        located_by="test",
        refined=True,
        stable_before=before,
        stable_after=after,
        turn=turn,
    )


def test_labels_come_from_the_fields() -> None:
    def make(special: SpecialPoint | None, branch: int = 0) -> OrbitPoint:
        # Only the fields a label reads.
        fake = object.__new__(OrbitPoint)
        object.__setattr__(fake, "special", special)
        object.__setattr__(fake, "branch", branch)
        return fake

    critical = make(_special(FOLD, "minimum", False, True))
    assert special_label(critical) == "C"
    assert special_label(critical, [critical]) == "F"  # C goes to the first one only
    assert special_label(make(_special(FOLD, "maximum", True, False))) == "F"
    assert special_label(make(_special(FOLD, "minimum", False, True), branch=2)) == "F"
    assert special_label(make(_special("symmetry_breaking", None, True, False))) == "D"
    assert special_label(make(_special("symmetry_breaking", None, False, False))) == "BP"
    assert special_label(make(_special("period_doubling", None, True, False))) == "PD"
    assert special_label(make(_special(GRAZING, None, False, False))) == "G"
    assert special_label(make(None)) is None


def test_the_reference_tree_records_and_document() -> None:
    options = ContinuationOptions(max_points=100)
    hopf = hopf_point(REFERENCE, options)
    settings = branch_settings(options)
    start = start_from_hopf(REFERENCE, options, hopf=hopf, settings=settings)
    tree = tree_records(REFERENCE, start, settings, switch=options.switch)
    records = [hopf_record(REFERENCE, hopf), *tree]
    text = json.dumps(records, allow_nan=False)  # strict JSON
    assert json.loads(text) == records
    document = continuation_document({"max_points": 100}, records, REFERENCE)
    assert document["format"] == "bogie.continuation" and document["version"] == 2
    table = document["special_points"]
    # The branch from A: the small cycles fold at 85.03 m/s (F), graze the flange (G) and turn
    # at the nonlinear critical speed C, in that order.
    assert [row["label"] for row in table][:3] == ["F", "G", "C"]
    fold, grazing, critical = table[:3]
    assert fold["speed"] == pytest.approx(85.0296, abs=1e-4)
    assert critical["speed"] == pytest.approx(76.9137, abs=1e-4)
    assert critical["max_abs_yw1"] > REFERENCE.eta  # on the flange
    assert grazing["max_abs_yw1"] == pytest.approx(REFERENCE.eta, abs=1e-9)
    assert all(row["refined"] and row["precision"] < 1e-6 for row in table[:3])
    assert document["branches"][0]["end"]["reason"] == "budget"


@pytest.mark.slow
def test_the_asymmetric_branch_from_d_is_what_a_simulation_settles_on() -> None:
    from bogie.studies.simulate import simulate

    options = ContinuationOptions(v_max=127.4)
    settings = branch_settings(options)
    start = start_from_hopf(REFERENCE, options, settings=settings)
    records = list(tree_records(REFERENCE, start, settings, switch="D"))
    [d] = [
        r for r in records if r["type"] == "orbit" and r["special"] and r["special"]["label"] == "D"
    ]
    # The end of the stable symmetric cycles, a regular point of the half-period map.
    assert d["symmetric"] and d["special"]["kind"] == "symmetry_breaking"
    assert d["special"]["refined"] and d["special"]["precision"] <= 1e-6
    assert d["value"] == pytest.approx(125.420259, abs=1e-5)
    asymmetric = [r for r in records if r["type"] == "orbit" and r["branch"] == 1]
    mirror = [r for r in records if r["type"] == "orbit" and r["branch"] == 2]
    assert len(asymmetric) == len(mirror) > 10
    for speed in (125.8, 126.5, 127.2):
        point = min(asymmetric, key=lambda r: abs(r["value"] - speed))
        assert point["stable"] and not point["symmetric"]
        assert abs(point["value"] - speed) < 0.1
        # From the orbit, disturbed, a long simulation settles back on it.
        disturbed = [x * (1 + 1e-4) for x in point["state"]]
        settled = simulate(
            REFERENCE, point["value"], disturbed, 40.0, sample_rate=0, rtol=1e-11, atol=1e-14
        )
        final = simulate(
            REFERENCE,
            point["value"],
            settled.y_final,
            3.0,
            sample_rate=0,
            rtol=1e-11,
            atol=1e-14,
        )
        yt = final.crossings.y[:, 4]
        sigma1, sigma2 = yt[final.crossings.section == 1], yt[final.crossings.section == 2]
        assert sigma1[-3:] == pytest.approx([point["sigma1_yt"][0]] * 3, rel=1e-4)
        assert sigma2[-3:] == pytest.approx([point["sigma2_yt"][0]] * 3, rel=1e-4)
        yw1 = final.crossings.y[final.crossings.section == 1, 0]
        assert yw1[-3:] == pytest.approx([point["sigma1_yw1"][0]] * 3, rel=1e-4)
        assert sigma1[-1] != pytest.approx(-sigma2[-1], rel=1e-4)  # asymmetric: R(S2) != S1
        times = final.crossings.t[final.crossings.section == 1]
        assert float(np.mean(np.diff(times[-4:]))) == pytest.approx(point["period"], rel=1e-5)
        # The mirror branch at the same speed: Sigma1 and R(Sigma2) swapped.
        twin = next(r for r in mirror if r["value"] == point["value"])
        assert twin["sigma1_yt"][0] == pytest.approx(-point["sigma2_yt"][0], rel=1e-6)
        assert twin["sigma1_yw1"][0] == pytest.approx(-point["sigma2_yw1"][0], rel=1e-6)


@pytest.mark.slow
def test_the_period_doubling_of_the_asymmetric_branch_is_where_a_refined_sweep_sees_it() -> None:
    from bogie.studies.sweep import SweepOptions, SweepResult, sweep

    options = ContinuationOptions(v_max=127.8)
    settings = branch_settings(options)
    start = start_from_hopf(REFERENCE, options, settings=settings)
    records = list(tree_records(REFERENCE, start, settings, switch="D"))
    asymmetric = [r for r in records if r["type"] == "orbit" and r["branch"] == 1]
    [pd] = [r for r in asymmetric if r["special"] and r["special"]["kind"] == "period_doubling"]
    assert pd["special"]["refined"] and pd["special"]["precision"] <= 1e-6
    assert pd["special"]["stable_before"] and not pd["special"]["stable_after"]
    # A sweep that follows the asymmetric cycle from 127.5 m/s, refined to 1 mm/s. The doubled
    # cycle's two points differ by some 1e-5 of the amplitude near the doubling, so the sweep
    # tells them apart at that tolerance, and waits 25 s for the slow divergence there.
    first = min(asymmetric, key=lambda r: abs(r["value"] - 127.5))
    result = SweepResult(REFERENCE)
    following = SweepOptions(
        v_start=127.5,
        v_end=128.0,
        dv=0.25,
        direction="up",
        transient=25.0,
        record=10.0,
        refine=1e-3,
        classify={"cluster_tol": 1e-6},
    )
    for record in sweep(REFERENCE, following, first["state"]):
        result.add(record)
    doubling = result.transitions()["up"][0]
    assert doubling.label == "period doubling 1 -> 2"
    assert doubling.after - doubling.before <= 1e-3
    assert abs(0.5 * (doubling.before + doubling.after) - pd["value"]) < 0.01
