"""The shipped presets: the bogie.preset format, the paper's printed values kept as printed in
every preset, the fitted ones of gao2012 inside their bounds, and (slow) its computed
bifurcation values pinned."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pydantic import ValidationError

from bogie import presets
from bogie.errors import ParameterError, PresetNotFoundError
from bogie.model.params import PARAMETER_NAMES
from bogie.studies.calibrate import CalibrationOptions, model_quantities

CALIBRATION = Path(__file__).resolve().parents[2] / "calibrations" / "gao2012.json"
# docs/model.md section 7, the "paper" column: printed by Gao, Li & Yue (2012).
PRINTED = {
    "lam": 0.056,
    "delta0": 0.056,
    "eps0": 0.0,
    "sigma": 0.056,
    "k0": 14.6e7,
    "eta": 9.1e-3,
    "f11": 6325.463e3,
    "f22": 5707.858e3,
    "f23": 14.420e3,
    "f33": 25.338,
    "mu": 0.15,
}


@pytest.mark.parametrize("name", presets.names())
def test_every_preset_says_where_each_value_comes_from(name: str) -> None:
    preset = presets.describe(name)
    assert set(preset.sources) == set(PARAMETER_NAMES) and preset.description
    literal = {"spin_preload"} if preset.params.spin_preload else set()  # the printed form
    assert {n for n, s in preset.sources.items() if s == "paper"} == {*PRINTED, *literal}
    assert {n: getattr(preset.params, n) for n in PRINTED} == PRINTED  # as printed, exactly
    assert presets.parse(name, preset.as_dict()) == preset


def test_a_malformed_preset_is_refused() -> None:
    document = presets.describe("reference").as_dict()
    with pytest.raises(ParameterError, match=r"is not a bogie\.preset document"):
        presets.parse("x", {**document, "format": "other"})
    with pytest.raises(ParameterError, match="must give every parameter a source"):
        presets.parse("x", {**document, "sources": {"lam": "paper"}})


def test_an_unknown_preset_is_said_in_one_way() -> None:
    """presets.unknown_message is the one text of a name that is no shipped preset: the
    look-up and the study options (the CLI's, the API's, a calibration's) say it word for
    word (the service adds its user presets: tests/app/test_presets.py)."""
    from bogie.studies.options import ParamsSpec

    said = presets.unknown_message("nope")
    assert said == f"unknown preset 'nope'; known: {', '.join(presets.names())}"
    with pytest.raises(PresetNotFoundError) as lookup:
        presets.get("nope")
    assert str(lookup.value) == said
    with pytest.raises(ValidationError) as options:
        ParamsSpec(preset="nope")
    assert [e["msg"] for e in options.value.errors()] == [f"Value error, {said}"]


def test_gao2012_was_fitted_within_bounds_to_the_published_values() -> None:
    preset = presets.describe("gao2012")
    fit = preset.fit
    assert fit is not None
    request = CalibrationOptions.model_validate(fit["request"])
    assert request.params.build().spin_preload is preset.params.spin_preload
    for unknown in request.unknowns:
        assert preset.sources[unknown.name] == "fitted"
        assert unknown.low <= getattr(preset.params, unknown.name) <= unknown.high
        assert unknown.name in preset.notes  # where the bounds come from
    asked = CalibrationOptions.model_validate(json.loads(CALIBRATION.read_text(encoding="utf-8")))
    assert [t.build().key for t in request.targets] == [t.build().key for t in asked.targets]
    assert fit["evaluations"] > 0 and fit["wall_time_s"] > 0 and fit["workers"] >= 1


@pytest.mark.slow
def test_gao2012_bifurcation_values_are_pinned() -> None:
    """Recomputed from the preset: V_A, V_C and V_D, and the fit's own record of them."""
    preset = presets.describe("gao2012")
    found = model_quantities(preset.params, ["hopf_speed", "fold_speed", "branch_point_speed"])
    assert found["hopf_speed"] == pytest.approx(V_A, abs=1e-6)
    assert found["fold_speed"] == pytest.approx(V_C, abs=1e-5)
    assert found["branch_point_speed"] == pytest.approx(V_D, abs=1e-5)
    recorded = {t["key"]: t["computed"] for t in (preset.fit or {})["targets"]}
    assert found.pop("branch_point_kind") == "symmetry_breaking"  # the paper's D
    for key, value in found.items():
        assert value == pytest.approx(recorded[key], abs=1e-6)
    assert found["hopf_speed"] == pytest.approx(90.065, rel=5e-4)
    assert found["fold_speed"] == pytest.approx(74.811, rel=5e-3)
    assert found["branch_point_speed"] == pytest.approx(125.03, rel=5e-3)


# Computed with the preset when it was fitted (scripts/fit_gao2012.py); the paper: 90.065,
# 74.811, 125.03 m/s.
V_A, V_C, V_D = 90.064885, 74.819504, 125.041319


def test_a_request_without_a_preset_gets_the_one_default() -> None:
    """presets.DEFAULT is the preset of every request that names none: the study options
    (the CLI's and the API's), the calibration's own request, and the page's first choice
    (tests/frontend/test_dashboard.py)."""
    from bogie.studies.options import ParamsSpec

    assert ParamsSpec().preset == presets.DEFAULT
    assert ParamsSpec().build() == presets.get(presets.DEFAULT)
    unknowns = [{"name": "kpy", "low": 1e6, "high": 1e7}]
    request = CalibrationOptions.model_validate(
        {"unknowns": unknowns, "targets": [{"quantity": "hopf_speed", "value": 90.0}]}
    )
    assert request.params.build() == presets.get(presets.DEFAULT)
