"""Attractor maps of the bogie: what the random starts find agrees with the continuation's
special points (rest while the stationary solution is stable, the symmetric cycles from C to
D, an asymmetric pair above D); the records are the same on one process or two and after a
resume; bad input is named."""

from __future__ import annotations

from contextlib import closing
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError

from bogie.cli import main
from bogie.dynamics.classify import PERIODIC, STATIONARY
from bogie.dynamics.executors import ProcessExecutor, SerialExecutor
from bogie.model import presets
from bogie.studies import registry
from bogie.studies.attractors import AttractorOptions, attractor_map
from bogie.studies.calibrate import model_quantities
from bogie.studies.sweep import SweepOptions, sweep

MAP = {"v_start": 70.0, "v_end": 130.0, "dv": 5.0, "starts": 30}


def options(**given: Any) -> AttractorOptions:
    return AttractorOptions.model_validate({**MAP, **given})


@pytest.fixture(scope="module")
def special_speeds() -> dict[str, float]:
    names = ["hopf_speed", "fold_speed", "branch_point_speed"]
    return model_quantities(presets.get("gao2012"), names)


@pytest.fixture(scope="module")
def records() -> list[dict[str, Any]]:
    found = options()
    with closing(ProcessExecutor(2)) as pool:
        return list(attractor_map(found.params.build(), found, pool))


def test_the_attractors_found_are_the_continuations(
    records: list[dict[str, Any]], special_speeds: dict[str, float]
) -> None:
    """gao2012 (V_C 74.8, V_A 90.1, V_D 125.0 m/s, by continuation): rest is an attractor
    below V_A only (from random starts or from the previous speed's rest); the stable
    symmetric cycles are found from random starts alone at every speed from C to D and at
    none outside; above D an asymmetric pair of cycles."""
    v_a, v_c, v_d = (special_speeds[n] for n in ("hopf_speed", "fold_speed", "branch_point_speed"))
    for record in records:
        speed, found = record["speed"], record["attractors"]
        rest = [a for a in found if a["kind"] == STATIONARY]
        assert bool(rest) == (speed < v_a), speed
        cycles = [a for a in found if a["label"] == "periodic 1/1, symmetric"]
        assert bool(cycles and cycles[0]["fraction"] > 0) == (v_c < speed < v_d), speed
        assert record["unresolved"] == 0
        assert sum(a["fraction"] for a in found) == pytest.approx(1.0)
        # The smallest start that hunts: none below C; above A every start hunts.
        smallest = record["smallest_hunting"]
        if speed < v_c:
            assert smallest is None
        if speed > v_a:
            index = [r["speed"] for r in records].index(speed)
            sizes = [options().size(start) for start in options().random_starts(index)]
            assert smallest["size"] == min(sizes)
    above = records[-1]
    pair = next(a for a in above["attractors"] if a["label"] == "periodic 1/1, asymmetric pair")
    assert above["speed"] > v_d and len(pair["members"]) == 2 and min(pair["members"]) > 0
    # Asymmetric: its Σ1 point is not its mirrored Σ2 point (the other member's Σ1 point).
    gap = np.abs(np.array(pair["section1"]) - np.array(pair["section2"]))
    assert np.max(gap / np.array(list(pair["amplitude"].values()))) > 0.05


def test_a_cycle_found_is_the_one_a_sweep_follows(records: list[dict[str, Any]]) -> None:
    """At 100 m/s the symmetric cycle's point on Σ1 is where a sweep's path from 12 mm
    crosses Σ1 (yt, yw1 within 1e-3 of their size: both settled to the classifier's
    tolerance)."""
    entry = next(
        a for r in records if r["speed"] == 100.0 for a in r["attractors"] if a["kind"] == PERIODIC
    )
    path = SweepOptions(
        v_start=100.0, v_end=100.0, dv=1.0, transient=20.0, record=5.0, disturbance={"yw1": 0.012}
    )
    (record,) = list(sweep(path.params.build(), path))
    np.testing.assert_allclose(record.section1[-1], entry["section1"][0], rtol=1e-3)


def test_the_records_are_the_same_on_one_process_or_two_and_after_a_resume(
    records: list[dict[str, Any]],
) -> None:
    study = registry.get("attractors")
    found = options(v_start=120.0, v_end=130.0, starts=12)
    alone = list(study.run(found, SerialExecutor()))
    with closing(ProcessExecutor(2)) as pool:
        assert list(study.run(found, pool)) == alone
    assert list(study.run(found, SerialExecutor(), alone[:1])) == alone[1:]
    assert [a["name"] for a in alone[0]["attractors"]] == ["a1", "a2"][
        : len(alone[0]["attractors"])
    ]


def test_the_same_seed_draws_the_same_starts_and_another_seed_others() -> None:
    one, again, other = options(), options(), options(seed=1)
    assert np.array_equal(one.random_starts(3), again.random_starts(3))
    assert not np.array_equal(one.random_starts(3), other.random_starts(3))
    assert not np.array_equal(one.random_starts(3), one.random_starts(4))
    inside = one.random_starts(0)
    assert max(one.size(start) for start in inside) <= 1.0


@pytest.mark.parametrize(
    ("given", "named"),
    [
        ({"box": {"yw9": 0.01}}, "yw9"),
        ({"box": {"yw1": -0.01}}, "greater than 0"),
        ({"box": {}}, "at least 1"),
        ({"segment": 2.0, "budget": 5.0}, "at least 3 segments"),
        ({"starts": 0}, "starts"),
        ({"dv": -5.0}, "sign"),
    ],
)
def test_bad_input_is_refused_naming_it(given: dict[str, Any], named: str) -> None:
    with pytest.raises(ValidationError, match=named):
        options(**given)


def test_the_command_line_refuses_bad_input_with_exit_status_2(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["attractors", "--from", "80", "--to", "90", "--dv", "5", "--box", "yw1=2", "--quiet"]
    assert main(argv) == 2
    assert "box" in capsys.readouterr().err
