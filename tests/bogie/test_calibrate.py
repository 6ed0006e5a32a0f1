"""Calibration recovers parameters from the bifurcation values they produce (known answers:
the targets are computed from chosen parameter values, the search starts elsewhere)."""

from __future__ import annotations

import pytest

from bogie import presets
from bogie.errors import ConvergenceError, InputError
from bogie.studies.calibrate import Target, Unknown, calibrate, model_quantities
from bogie.studies.continuation import fold_of_cycles

REFERENCE = presets.get("reference")


def test_one_unknown_from_the_linear_critical_speed() -> None:
    truth = model_quantities(REFERENCE.replace(kpy=4.2e6), ["hopf_speed"], 40.0, 140.0)
    evaluations = list(calibrate(REFERENCE, [Unknown("kpy", 1e6, 1e7)],
                                 [Target("hopf_speed", truth["hopf_speed"])]))  # fmt: skip
    answer = evaluations[-1]
    assert answer.converged and not any(e.converged for e in evaluations[:-1])
    assert answer.values["kpy"] == pytest.approx(4.2e6, rel=1e-6)
    assert abs(answer.residuals["hopf_speed"]) <= 1e-7
    assert [e.purpose for e in evaluations[:2]] == ["bracket", "bracket"]
    assert len(evaluations) <= 15
    # What an evaluation reports is what the model gives there.
    again = model_quantities(REFERENCE.replace(**answer.values), ["hopf_speed"], 40.0, 140.0)
    assert again == answer.quantities


def test_two_unknowns_from_the_hopf_speed_and_frequency() -> None:
    truth = model_quantities(REFERENCE.replace(kpy=4.0e6, ksy=2.0e5),
                             ["hopf_speed", "hopf_frequency"], 40.0, 140.0)  # fmt: skip
    evaluations = list(calibrate(
        REFERENCE, [Unknown("kpy", 1e6, 1e7), Unknown("ksy", 5e4, 5e5)],
        [Target(name, value) for name, value in truth.items()], rtol=1e-8,
    ))  # fmt: skip
    answer = evaluations[-1]
    assert answer.converged and answer.error <= 1e-8
    assert answer.values["kpy"] == pytest.approx(4.0e6, rel=1e-5)
    assert answer.values["ksy"] == pytest.approx(2.0e5, rel=1e-5)
    assert evaluations[0].values == {"kpy": 3e6, "ksy": 1.6e5}  # from the preset's values
    assert {e.purpose for e in evaluations} == {"step", "jacobian"}


def test_bounds_that_do_not_bracket_the_target_are_reported() -> None:
    with pytest.raises(ConvergenceError, match=r"does not bracket hopf_speed = 200"):
        list(calibrate(REFERENCE, [Unknown("kpy", 1e6, 1e7)], [Target("hopf_speed", 200.0)]))


@pytest.mark.parametrize(
    ("unknowns", "targets", "message"),
    [
        ([Unknown("kpy", 1e6, 1e7)], [], "as many unknowns as targets"),
        ([Unknown("kpy", 1e6, 1e7), Unknown("kpy", 1e6, 2e7)],
         [Target("hopf_speed", 80.0), Target("fold_speed", 70.0)], "unknowns must differ"),
    ],
)  # fmt: skip
def test_misuse_is_an_input_error(unknowns: list, targets: list, message: str) -> None:
    with pytest.raises(InputError, match=message):
        list(calibrate(REFERENCE, unknowns, targets))


def test_unknowns_and_targets_are_validated() -> None:
    with pytest.raises(InputError, match="unknown parameter 'k_py'"):
        Unknown("k_py", 1.0, 2.0)
    with pytest.raises(InputError, match="low < high"):
        Unknown("kpy", 2.0, 1.0)
    with pytest.raises(InputError, match="unknown quantity 'speed'"):
        Target("speed", 80.0)
    with pytest.raises(InputError, match="finite and > 0"):
        Target("hopf_speed", float("nan"))


@pytest.mark.slow
def test_one_unknown_from_the_nonlinear_critical_speed() -> None:
    truth = fold_of_cycles(REFERENCE.replace(mu=0.16)).value
    evaluations = list(calibrate(REFERENCE, [Unknown("mu", 0.14, 0.18)],
                                 [Target("fold_speed", truth)], rtol=1e-6))  # fmt: skip
    answer = evaluations[-1]
    assert answer.converged and answer.values["mu"] == pytest.approx(0.16, rel=1e-4)
