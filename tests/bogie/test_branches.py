"""The bogie's branch tree as data: labels derived from the special points' fields, JSON records
(strict JSON: no NaN, no numpy scalars), the bogie.continuation document and its table."""

from __future__ import annotations

import json

import pytest

from bogie import presets
from bogie.dynamics.periodic import FOLD, GRAZING, OrbitPoint, SpecialPoint
from bogie.studies.branches import continuation_document, special_label, tree_records
from bogie.studies.continuation import branch_settings, start_from_hopf
from bogie.studies.stationary import hopf_point, hopf_record

REFERENCE = presets.get("reference")


def _special(kind: str, turn: str | None, before: bool, after: bool) -> SpecialPoint:
    return SpecialPoint(kind=kind, precision=1e-9, located_by="test", refined=True,
                        stable_before=before, stable_after=after, turn=turn)  # fmt: skip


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
    hopf = hopf_point(REFERENCE, 40.0, 140.0)
    settings = branch_settings(40.0, 140.0, max_points=100)
    start = start_from_hopf(REFERENCE, hopf=hopf, settings=settings)
    records = [hopf_record(REFERENCE, hopf), *tree_records(REFERENCE, start, settings)]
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
