"""Cycles that few starts settled on are checked by shooting: on the quintic Hopf form, whose
cycles' multipliers are known, a start that lingers on the unstable cycle is told periodic by
the ensemble engine, and the check makes it unresolved; the stable cycle and rest stay; so
too where the starts are met one after another, as a basin image meets them."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from bogie.dynamics.classify import PERIODIC, STATIONARY
from bogie.dynamics.cycle_check import Unstable, confirmed, largest_multiplier, unless_unstable
from bogie.dynamics.ensemble import (
    UNRESOLVED,
    EnsembleSpec,
    group_attractors,
    join,
    settle,
    settle_many,
)
from bogie.dynamics.executors import SerialExecutor
from bogie.dynamics.integration import Section
from tests.bogie.systems import QUINTIC_HOPF

MU = -0.09  # r' = r (mu + r^2 - r^4), theta' = 1


def radius(sign: float) -> float:
    """The unstable (sign -1) or the stable (+1) cycle's radius."""
    return math.sqrt((1 + sign * math.sqrt(1 + 4 * MU)) / 2)


def multiplier(r: float) -> float:
    """exp(2 pi F'(r)), F(r) = r (mu + r^2 - r^4): the cycle's radial multiplier."""
    return math.exp(2 * math.pi * (2 * r**2 - 4 * r**4))


def spec() -> EnsembleSpec:
    return EnsembleSpec(
        QUINTIC_HOPF,
        np.array([MU, 1.0]),
        Section.zero_of(2, 1, side_index=0),
        (0, 1),
        np.array([1.2, 1.2]),
        segment=2 * math.pi,
        budget=40 * math.pi,
        integrator={"rtol": 1e-10, "atol": 1e-12},
    )


def test_the_multipliers_of_both_cycles_are_the_analytic_ones() -> None:
    """Shooting from a start settled on each cycle gives exp(2 pi F'(r)) to 1e-6."""
    for sign in (-1, 1):
        r = radius(sign) * (1 + 1e-9 * sign)
        settled = settle(spec(), np.array([r, 0.0]))
        assert settled.kind == PERIODIC
        assert largest_multiplier(spec(), settled) == pytest.approx(
            multiplier(radius(sign)), rel=1e-6
        )
    assert multiplier(radius(-1)) > 1 > multiplier(radius(1))


def test_a_start_lingering_on_the_unstable_cycle_is_not_an_attractor() -> None:
    """200 random starts (rest inside the unstable cycle of radius 0.32, the stable one of
    radius 0.95 outside) and one a hair outside the unstable cycle: the engine tells that one
    periodic (a cycle of one start, 0.5 %); after the check it is unresolved, for the unstable
    cycle's multiplier, and the attractors are rest and the stable cycle."""
    starts = np.random.default_rng(2).uniform(-1.2, 1.2, (200, 2))
    lingering = np.array([[radius(-1) * (1 + 1e-9), 0.0]])
    settled = settle_many(spec(), np.concatenate([starts, lingering]))
    assert settled[-1].kind == PERIODIC
    before = group_attractors(settled, spec().scale, spec().tolerance)
    assert len(before) == 3
    told, after = confirmed(SerialExecutor(), spec(), settled, len(starts) + 1)
    assert told[-1].kind == UNRESOLVED
    assert (
        told[-1].reason
        == f"lingered on an unstable cycle (largest multiplier {multiplier(radius(-1)):.6g})"
    )
    assert told[:-1] == settled[:-1]
    assert sorted(g.kind for g in after) == [PERIODIC, STATIONARY]


def test_starts_met_one_after_another_on_an_unstable_cycle_are_unresolved() -> None:
    """As a basin image meets them: the stable cycle is kept; the first start on the unstable
    cycle is checked and unresolved, and so is a second one on it (known unstable, with its
    multiplier); the attractors are the stable cycle alone."""
    stable = settle(spec(), np.array([radius(1), 0.0]))
    lingering = [
        settle(spec(), np.array([radius(-1) * (1 + 1e-9), 0.0])),
        settle(spec(), np.array([0.0, radius(-1) * (1 + 2e-9)])),
    ]
    groups: list[Any] = []
    unstable = Unstable()
    told = []
    for index, one in enumerate([stable, *lingering]):
        checked = unless_unstable(spec(), one, index, groups, unstable)
        join(groups, checked, index, spec().scale, spec().tolerance)
        told.append(checked)
    assert [one.kind for one in told] == [PERIODIC, UNRESOLVED, UNRESOLVED]
    assert (
        told[1].reason
        == told[2].reason
        == (f"lingered on an unstable cycle (largest multiplier {multiplier(radius(-1)):.6g})")
    )
    assert [g.kind for g in groups] == [PERIODIC] and len(unstable.cycles) == 1
