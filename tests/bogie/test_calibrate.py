"""Calibration recovers parameters from the bifurcation values they produce (known answers:
the targets are computed from chosen parameter values, the search starts elsewhere), reports
what the targets cannot identify, resumes from its stored evaluations, and names bad input."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict
from typing import Any

import pytest
from pydantic import ValidationError

from bogie import BogieParams, presets, state
from bogie.errors import InputError
from bogie.studies import registry
from bogie.studies.branches import tree_records
from bogie.studies.calibrate import (
    Calibration,
    CalibrationOptions,
    Evaluation,
    SearchSpec,
    Target,
    Unknown,
    calibrate,
    calibration_document,
    fit_evaluations,
    model_quantities,
    request_record,
)
from bogie.studies.continuation import (
    ContinuationOptions,
    branch_settings,
    simulated_cycle,
    start_from_hopf,
)
from bogie.studies.options import ParamsSpec

REFERENCE = presets.get("reference")
HOPF = ("hopf_speed", "hopf_frequency")


def _request(
    params: BogieParams, unknowns: Sequence[Unknown], targets: Sequence[Target], **settings: Any
) -> CalibrationOptions:
    """The calibration of ``params`` (the reference preset with what differs from it) for
    these unknowns and targets, with these settings."""
    base = REFERENCE.model_dump()
    changed = {k: v for k, v in params.model_dump().items() if v != base[k]}
    return CalibrationOptions(
        params={"preset": "reference", "overrides": changed},
        unknowns=[asdict(u) for u in unknowns],
        targets=[t.as_dict() for t in targets],
        **settings,
    )


def _run(
    params: BogieParams,
    unknowns: Sequence[Unknown],
    targets: Sequence[Target],
    resume: Sequence[Mapping[str, Any]] = (),
    **settings: Any,
) -> tuple[list[Evaluation], Calibration]:
    items = list(calibrate(_request(params, unknowns, targets, **settings), resume=resume))
    assert isinstance(items[-1], Calibration)
    assert all(isinstance(i, Evaluation) for i in items[:-1])
    return items[:-1], items[-1]


def read_back(evaluations: list[Evaluation], result: Calibration) -> Calibration:
    """The result read back from the document of its records (through JSON)."""
    records = [*(e.as_dict() for e in evaluations), result.as_dict()]
    document = json.loads(json.dumps(calibration_document({}, records)))
    assert not isinstance(document["evaluations"], int)  # the records: no count of the fit's
    return Calibration.from_dict(document)


def test_the_least_squares_evaluations_are_counted_from_a_documents_records() -> None:
    def records(*purposes: str) -> list[dict[str, str]]:
        return [{"type": "evaluation", "purpose": p} for p in purposes]

    assert fit_evaluations(records("start", "jacobian", "step")) == 3
    # After a search, from its best candidate (a start of its own), or from the start, which
    # is yielded once, before the search.
    assert fit_evaluations(records("start", "search", "search", "start", "jacobian")) == 2
    assert fit_evaluations(records("start", "search", "search", "jacobian", "step")) == 3
    assert fit_evaluations(records("start", "search")) == 1
    with pytest.raises(InputError, match="has not finished"):
        Calibration.from_dict(calibration_document({}, records("start")))


def _targets(params, quantities, **weights) -> list[Target]:
    found = model_quantities(params, quantities)
    return [Target(q, found[q], weight=weights.get(q, 1.0)) for q in quantities]


def test_two_unknowns_are_recovered_from_the_hopf_point() -> None:
    truth = REFERENCE.replace(kpy=4.0e6, ksy=2.0e5)
    evaluations, result = _run(
        REFERENCE, [Unknown("kpy", 1e6, 1e7), Unknown("ksy", 5e4, 5e5)], _targets(truth, HOPF)
    )
    fitted = {u["name"]: u["fitted"] for u in result.unknowns}
    assert fitted["kpy"] == pytest.approx(4.0e6, rel=1e-6)
    assert fitted["ksy"] == pytest.approx(2.0e5, rel=1e-6)
    assert result.converged and result.params.kpy == fitted["kpy"]
    assert all(abs(t["relative_error"]) < 1e-9 for t in result.targets)
    assert [u["at_bound"] for u in result.unknowns] == [None, None]
    assert [u["scale"] for u in result.unknowns] == ["log", "log"]  # they span a decade
    assert evaluations[0].purpose == "start" and evaluations[0].values == {"kpy": 3e6, "ksy": 1.6e5}
    assert [e.index for e in evaluations] == list(range(len(evaluations)))
    assert result.evaluations == len(evaluations)
    assert not result.unidentified and len(result.singular_values) == 2
    # What an evaluation reports is what the model gives there.
    last = evaluations[-1]
    assert model_quantities(REFERENCE.replace(**last.values), HOPF) == last.quantities
    assert read_back(evaluations, result) == result


def test_an_unknown_on_its_bound_is_reported() -> None:
    truth = REFERENCE.replace(kpy=4.0e6)
    _, result = _run(REFERENCE, [Unknown("kpy", 1e6, 3.5e6)], _targets(truth, ["hopf_speed"]))
    assert result.unknowns[0]["fitted"] == pytest.approx(3.5e6, rel=1e-8)
    assert result.unknowns[0]["at_bound"] == "high"
    assert result.targets[0]["relative_error"] != pytest.approx(0.0, abs=1e-6)


def test_a_product_is_identified_its_factors_are_not() -> None:
    """Without primary vertical stiffness and damping, kpx and dw enter the equations only as
    kpx * dw**2: the targets fix that product, and the report names the free direction
    d ln kpx + 2 d ln dw = 0."""
    base = REFERENCE.replace(kpz=0.0, cpz=0.0)
    truth = base.replace(kpx=1.2e7, dw=1.0)
    _, result = _run(
        base.replace(kpx=9e6, dw=1.05),
        [Unknown("kpx", 3e6, 3e7), Unknown("dw", 0.8, 1.2)],
        _targets(truth, HOPF),
    )
    fitted = {u["name"]: u["fitted"] for u in result.unknowns}
    assert fitted["kpx"] * fitted["dw"] ** 2 == pytest.approx(1.2e7, rel=1e-6)
    assert all(abs(t["relative_error"]) < 1e-8 for t in result.targets)
    small, large = sorted(result.singular_values)
    assert small < 1e-4 * large
    (free,) = result.unidentified
    assert free["combination"]["kpx"] == pytest.approx(1.0)
    assert free["combination"]["dw"] == pytest.approx(-0.5, abs=1e-4)
    # d ln(quantity) / d ln(parameter): the dw column is twice the kpx one.
    for row in result.sensitivity:
        assert row[1] == pytest.approx(2 * row[0], rel=1e-4, abs=1e-8)


def test_more_unknowns_than_targets_with_a_prior() -> None:
    truth = REFERENCE.replace(kpy=3.5e6, ksy=1.8e5)
    unknowns = [Unknown("kpy", 1e6, 1e7), Unknown("ksy", 5e4, 5e5), Unknown("csy", 1e4, 6e4)]
    _, result = _run(
        REFERENCE,
        unknowns,
        _targets(truth, HOPF, hopf_speed=100.0, hopf_frequency=100.0),
        prior=1e-3,
    )
    assert all(abs(t["relative_error"]) < 1e-6 for t in result.targets)
    assert len(result.unidentified) == 1  # three unknowns, two targets
    assert result.unknowns[2]["scale"] == "linear"


def test_an_interrupted_calibration_resumes_from_its_evaluations() -> None:
    truth = REFERENCE.replace(kpy=4.0e6, ksy=2.0e5)
    unknowns = [Unknown("kpy", 1e6, 1e7), Unknown("ksy", 5e4, 5e5)]
    targets = _targets(truth, HOPF)
    whole, answer = _run(REFERENCE, unknowns, targets)
    cut, stopped = _run(REFERENCE, unknowns, targets, max_evaluations=5)
    assert not stopped.converged and "5 evaluations used" in stopped.message
    records = [e.as_dict() for e in cut]
    resumed, again = _run(REFERENCE, unknowns, targets, resume=records)
    assert [e.stored for e in resumed[:5]] == [True] * 5
    assert [e.u for e in resumed] == [e.u for e in whole]
    assert again.as_dict() == answer.as_dict()


def test_the_hopf_type_is_a_one_sided_constraint() -> None:
    found = model_quantities(REFERENCE, ["hopf_speed", "hopf_type"])
    assert found["hopf_type"] == "supercritical" and found["hopf_cycle_offset"] > 0
    without = model_quantities(REFERENCE.replace(spin_preload=False), ["hopf_type"])
    assert without["hopf_type"] == "subcritical" and without["hopf_cycle_offset"] < 0
    targets = [Target("hopf_speed", found["hopf_speed"]), Target("hopf_type", "supercritical")]
    evaluations, result = _run(REFERENCE, [Unknown("kpy", 1e6, 1e7)], targets)
    assert evaluations[0].residuals == {"hopf_speed": 0.0, "hopf_type": 0.0}
    assert result.targets[1]["met"] and result.targets[1]["relative_error"] is None
    asked = [Target("hopf_speed", found["hopf_speed"]), Target("hopf_type", "subcritical")]
    first = next(calibrate(_request(REFERENCE, [Unknown("kpy", 1e6, 1e7)], asked)))
    miss = 1 + found["hopf_cycle_offset"] / found["hopf_speed"] / 1e-5
    assert first.residuals["hopf_type"] == pytest.approx(miss)


def test_the_branch_point_kind_is_a_one_sided_constraint() -> None:
    """The stable symmetric cycles of the reference end at a symmetry-breaking point D; with a
    longer, lighter bogie at a Neimark-Sacker point, 3.24 m/s before the symmetry breaking."""
    kind = Target("branch_point_kind", "symmetry_breaking")
    found = model_quantities(REFERENCE, ["branch_point_speed", kind])
    assert found["branch_point_kind"] == "symmetry_breaking"
    assert found["branch_point_speed"] == pytest.approx(125.420259, abs=1e-5)
    assert found["branch_point_kind_lead"] == 1e-3  # no other kind follows within 0.1 %
    other = model_quantities(REFERENCE.replace(lt=1.3, mw=1800.0), ["branch_point_speed", kind])
    assert other["branch_point_kind"] == "neimark_sacker"
    assert other["branch_point_speed"] == pytest.approx(129.9195, abs=1e-3)
    assert other["branch_point_kind_lead"] == pytest.approx(
        -(133.1581 - 129.9195) / 129.9195, abs=1e-5
    )
    with pytest.raises(InputError, match="branch_point_kind is one of"):
        Target("branch_point_kind", "fold")


@pytest.mark.slow
def test_unknowns_are_recovered_from_the_fold_and_the_branch_point() -> None:
    truth = REFERENCE.replace(lt=1.3, mw=1800.0)
    quantities = ["fold_speed", "fold_period", "branch_point_speed"]
    evaluations, result = _run(
        REFERENCE, [Unknown("lt", 1.0, 1.5), Unknown("mw", 1000, 2200)], _targets(truth, quantities)
    )
    fitted = {u["name"]: u["fitted"] for u in result.unknowns}
    assert fitted["lt"] == pytest.approx(1.3, rel=1e-4)
    assert fitted["mw"] == pytest.approx(1800.0, rel=1e-4)
    assert not result.unidentified
    base = next(e for e in evaluations if e.purpose == "start")
    assert base.quantities["fold_speed"] == pytest.approx(76.913684, abs=1e-5)


def _margin(record: dict) -> float:
    negative = [re for re, im in record["half_multipliers"] if abs(im) < 1e-9 and re < 0]
    return 1.0 + min(negative, default=0.0)


def test_the_symmetry_margin_is_read_on_the_stable_symmetric_cycles_from_c_to_below_d() -> None:
    """Against the continuation study's records of the branch from A: at D a half-period
    multiplier is -1 (a margin of 0); the margin is the smallest between C and 1 % below D."""
    found = model_quantities(REFERENCE, ["symmetry_margin", "branch_point_speed"])
    options = ContinuationOptions()
    settings = branch_settings(options)
    start = start_from_hopf(REFERENCE, options, settings=settings)
    between, d = [], None
    for record in tree_records(REFERENCE, start, settings, switch=options.switch):
        label = (record.get("special") or {}).get("label")
        if label == "D":
            d = record
            break
        if label == "C" or between:
            between.append(record)
    assert d is not None and d["value"] == pytest.approx(found["branch_point_speed"], abs=1e-9)
    assert _margin(d) == pytest.approx(0.0, abs=1e-5)
    below = [_margin(r) for r in between if r["stable"] and r["value"] < 0.99 * d["value"]]
    assert found["symmetry_margin"] == pytest.approx(min(below), abs=1e-12)
    assert 0.2 < found["symmetry_margin"] < 0.4  # the reference: 0.284
    first = next(
        calibrate(
            _request(
                REFERENCE,
                [Unknown("kpy", 1e6, 1e7)],
                [Target("hopf_speed", 85.0), Target("symmetry_margin", 0.5)],
            )
        )
    )
    assert first.residuals["symmetry_margin"] == pytest.approx(
        (0.5 - found["symmetry_margin"]) / 0.5
    )
    met = next(
        calibrate(
            _request(
                REFERENCE,
                [Unknown("kpy", 1e6, 1e7)],
                [Target("hopf_speed", 85.0), Target("symmetry_margin", 0.1)],
            )
        )
    )
    assert met.residuals["symmetry_margin"] == 0.0


def test_the_base_frequency_is_the_cycle_corrected_at_its_speed() -> None:
    """Against the stable cycle that a simulation settles on at that speed (between C, D)."""
    found = model_quantities(REFERENCE, [Target("base_frequency", 3.1, speed=90.0)])
    assert set(found) == {"base_frequency@90"}
    _, period = simulated_cycle(REFERENCE, 90.0, state(yw1=0.012), transient=60.0, tol=1e-7)
    assert 1 / found["base_frequency@90"] == pytest.approx(period, rel=1e-8)


@pytest.mark.parametrize(
    ("unknowns", "targets", "message"),
    [
        ([Unknown("kpy", 1e6, 1e7)], [], "targets"),
        (
            [Unknown("kpy", 1e6, 1e7), Unknown("kpy", 1e6, 2e7)],
            [Target("hopf_speed", 80.0)],
            "unknowns must differ",
        ),
        (
            [Unknown("kpy", 4e6, 1e7)],
            [Target("hopf_speed", 80.0)],
            r"base value of kpy, 3e\+06, is outside its bounds \[4e\+06, 1e\+07\]",
        ),
        ([Unknown("kpy", 1e6, 1e7)], [Target("hopf_type", "subcritical")], "are constraints"),
    ],
)
def test_misuse_is_refused_by_the_options(unknowns: list, targets: list, message: str) -> None:
    with pytest.raises(ValidationError, match=message):
        _request(REFERENCE, unknowns, targets)


def test_a_target_the_model_cannot_reach_from_the_start_is_named() -> None:
    # The supercritical branch from A (84.93 m/s) turns at 85.03: it leaves [40, 85] first.
    message = r"the target fold_speed cannot be computed from the start: .*no fold of cycles C"
    with pytest.raises(InputError, match=message + r" in \[40.0, 85.0\]"):
        next(
            calibrate(
                _request(
                    REFERENCE, [Unknown("kpy", 1e6, 1e7)], [Target("fold_speed", 75.0)], v_max=85.0
                )
            )
        )


def test_unknowns_and_targets_are_validated() -> None:
    with pytest.raises(InputError, match="unknown parameter 'k_py'"):
        Unknown("k_py", 1.0, 2.0)
    with pytest.raises(InputError, match="unknown parameter 'spin_preload'"):
        Unknown("spin_preload", 0.0, 1.0)
    with pytest.raises(InputError, match="low < high"):
        Unknown("kpy", 2.0, 1.0)
    with pytest.raises(InputError, match="log-scaled kpz needs low > 0"):
        Unknown("kpz", 0.0, 1.0, scale="log")
    with pytest.raises(InputError, match="unknown quantity 'speed'"):
        Target("speed", 80.0)
    with pytest.raises(InputError, match="finite and > 0"):
        Target("hopf_speed", math.nan)
    with pytest.raises(InputError, match="hopf_type is one of"):
        Target("hopf_type", "sub")
    with pytest.raises(InputError, match="base_frequency needs the speed"):
        Target("base_frequency", 3.9)
    with pytest.raises(InputError, match="weight of fold_speed must be finite and > 0"):
        Target("fold_speed", 75.0, weight=0.0)
    assert Unknown("kpy", 1e6, 1e7).log and not Unknown("lt", 1.0, 1.5).log
    assert Unknown("kpy", 1e6, 1e7).from_u(Unknown("kpy", 1e6, 1e7).to_u(3e6)) == pytest.approx(3e6)


ONE_UNKNOWN = {
    "unknowns": [{"name": "kpy", "low": 1e6, "high": 1e7}],
    "targets": [{"quantity": "hopf_speed", "value": 80.0}],
}
SWEEP = {"v_start": 90.0, "v_end": 91.0, "dv": 0.5}
# A request's "params" that every study refuses.
BAD_PARAMS = [
    pytest.param({"preset": "nope"}, id="unknown preset"),
    pytest.param({"preset": "no pe"}, id="malformed name"),
    pytest.param({"preset": "reference", "overrides": {"m_w": 1.0}}, id="unknown parameter"),
    pytest.param({"preset": "reference", "overrides": {"mw": -1.0}}, id="out of range"),
    pytest.param({"preset": "reference", "overrides": {"mw": "heavy"}}, id="not a number"),
    pytest.param({"preset": "reference", "colour": "red"}, id="unknown key"),
    pytest.param(
        {"preset": "reference", "values": presets.get("gao2012").model_dump()},
        id="a shipped name, other values",
    ),
    pytest.param({"preset": "mine", "values": {"mw": 1.0}}, id="values not in full"),
    pytest.param(["reference"], id="not an object"),
]


@pytest.mark.parametrize("params", BAD_PARAMS)
def test_a_calibration_refuses_a_bad_bogie_in_the_words_of_every_study(params: object) -> None:
    """The request's ``params`` are read by ParamsSpec, the study options' (not by rules of
    its own): what a sweep says of them, a calibration says, field by field."""
    with pytest.raises(ValidationError) as sweep:
        registry.get("sweep").parse({**SWEEP, "params": params})
    said = "; ".join(
        ".".join(map(str, e["loc"])) + ": " + e["msg"].removeprefix("Value error, ")
        for e in sweep.value.errors()
    )
    with pytest.raises(ValidationError) as calibration:
        registry.get("calibration").parse({**ONE_UNKNOWN, "params": params})
    assert (
        "; ".join(
            ".".join(map(str, e["loc"])) + ": " + e["msg"].removeprefix("Value error, ")
            for e in calibration.value.errors()
        )
        == said
    )


def test_a_calibration_s_bogie_is_the_study_options_one() -> None:
    params = {"preset": "reference", "overrides": {"kpy": 3.5e6, "spin_preload": False}}
    request = CalibrationOptions.model_validate({**ONE_UNKNOWN, "params": params})
    options = registry.get("sweep").parse({**SWEEP, "params": params}).params
    assert isinstance(request.params, ParamsSpec) and request.params == options
    truth = REFERENCE.replace(kpy=3.5e6, spin_preload=False)
    assert request.params.build() == options.build() == truth
    assert request_record(request)["params"] == options.model_dump(mode="json")
    default = CalibrationOptions.model_validate(ONE_UNKNOWN).params
    assert default == ParamsSpec()  # the one default too


def test_a_search_first_then_the_least_squares_recover_two_unknowns() -> None:
    """With a global stage (differential evolution from the start and a Latin hypercube) the
    least squares starts from the best candidate and recovers the truth; staged, the costly
    motion target is computed only for candidates whose other targets are near."""
    truth = REFERENCE.replace(kpy=4.0e6, ksy=2.0e5)
    attractor = Target(
        "attractor",
        "stationary",
        speed=80.0,
        protocol={
            "start": 79.0,
            "dv": 0.5,
            "transient": 3.0,
            "record": 3.0,
            "disturbance": {"yw1": 0.0005},
        },
    )
    targets = [*_targets(truth, HOPF), attractor]
    items = list(
        calibrate(
            _request(
                REFERENCE,
                [Unknown("kpy", 1e6, 1e7), Unknown("ksy", 5e4, 5e5)],
                targets,
                search=SearchSpec(population=10, generations=2, seed=1, stage=1e-2),
            )
        )
    )
    *evaluations, result = items
    assert isinstance(result, Calibration)
    searched = [e for e in evaluations if e.purpose == "search"]
    assert len(searched) <= 30 and evaluations[0].purpose == "start"
    assert [e.purpose for e in evaluations[1 : 1 + len(searched)]] == ["search"] * len(searched)
    skipped = [e for e in searched if e.quantities.get("attractor@80_up_skipped")]
    computed = [e for e in searched if "attractor@80_up" in e.quantities]
    assert skipped and len(skipped) + len(computed) == len(searched)
    for e in skipped:  # (their Hopf targets miss by more than the stage)
        assert sum(r**2 for k, r in e.residuals.items() if k != "attractor@80_up") > 1e-2
    fitted = {u["name"]: u["fitted"] for u in result.unknowns}
    assert fitted == pytest.approx({"kpy": 4.0e6, "ksy": 2.0e5}, rel=1e-6)
    assert result.settings["search"] == {
        "population": 10,
        "generations": 2,
        "seed": 1,
        "stage": 1e-2,
    }
    assert read_back(evaluations, result) == result  # the least squares' count, not the search's


def test_a_search_may_start_where_the_model_has_no_answer() -> None:
    """The reference's Hopf point (84.93 m/s) lies outside [88, 100] m/s: the least squares
    alone cannot start there; a search first makes the start a failed evaluation and
    recovers kpy from its best candidate; where no candidate has an answer either, the error
    says so."""
    targets = _targets(REFERENCE.replace(kpy=2.0e6), HOPF)  # V_A 90.16 m/s
    unknowns = [Unknown("kpy", 1e6, 1e7)]
    with pytest.raises(InputError, match="cannot be computed from the start"):
        next(calibrate(_request(REFERENCE, unknowns, targets, v_min=88.0, v_max=100.0)))
    search = SearchSpec(population=6, generations=1, seed=3)
    *evaluations, result = calibrate(
        _request(REFERENCE, unknowns, targets, v_min=88.0, v_max=100.0, search=search)
    )
    assert evaluations[0].purpose == "start" and "hopf_speed" in evaluations[0].failure
    assert isinstance(result, Calibration)
    assert result.unknowns[0]["fitted"] == pytest.approx(2.0e6, rel=1e-6)
    with pytest.raises(InputError, match="at any candidate of the search"):
        list(
            calibrate(
                _request(REFERENCE, unknowns, targets, v_min=200.0, v_max=210.0, search=search)
            )
        )


def test_the_summary_shows_targets_without_a_relative_error() -> None:
    """The CLI's summary of a calibration whose targets include a symmetry margin, the
    criticality of D and a Lyapunov exponent (no relative error: met, or the residual)."""
    from bogie.studies.calibrate.study import summary

    def target(key: str, computed: object, value: object, residual: float, **extra) -> dict:
        return {
            "key": key,
            "quantity": key.split("@")[0].rstrip("1"),
            "unit": "-",
            "computed": computed,
            "value": value,
            "residual": residual,
            "relative_error": None,
            **extra,
        }

    document = {
        "finished": True,
        "converged": False,
        "evaluations": [{}] * 3,
        "message": "stopped",
        "cost": 1.5,
        "unknowns": [],
        "singular_values": [1.0],
        "unidentified": [],
        "targets": [
            {
                "key": "hopf_speed",
                "quantity": "hopf_speed",
                "unit": "m/s",
                "computed": 90.1,
                "value": 90.0,
                "residual": 0.2,
                "relative_error": 1.1e-3,
            },
            target("symmetry_margin", 0.1875, 0.1, 0.0, met=True),
            target("branch_point_criticality", "supercritical", "subcritical", 0.98, met=False),
            target("lyapunov1@125.5", 0.0205, 0.2544, -23.4),
        ],
    }
    lines = summary(document).splitlines()
    assert any("hopf_speed [m/s]" in line and "1.10e-03" in line for line in lines)
    assert any(
        line.split()[:2] == ["symmetry_margin", "0.1875"] and line.endswith(" met")
        for line in lines
    )
    assert any("branch_point_criticality" in line and line.endswith("NOT met") for line in lines)
    assert any("lyapunov1@125.5" in line and line.endswith("res. -23.4") for line in lines)
