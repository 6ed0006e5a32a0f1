"""Special points located as regular points of the right problem, and the branches started
there, on systems whose answers are known exactly: a symmetry-breaking pitchfork of cycles, a
period-doubling cascade, a grazing of a switching surface."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bogie.dynamics.branching import BranchEnd, BranchStart, follow_tree
from bogie.dynamics.periodic import (
    GRAZING,
    PERIOD_DOUBLING,
    SYMMETRY_BREAKING,
    OrbitPoint,
    OrbitSettings,
    continue_orbits,
    start_from_guess,
)
from bogie.errors import InputError
from tests.bogie.systems import CASCADE, GRAZER, SYMMETRY_BREAKER


def _tree(records: list[OrbitPoint | BranchStart | BranchEnd]) -> tuple[
    dict[int, BranchStart], dict[int, list[OrbitPoint]], dict[int, BranchEnd]
]:  # fmt: skip
    starts = {r.branch: r for r in records if isinstance(r, BranchStart)}
    ends = {r.branch: r for r in records if isinstance(r, BranchEnd)}
    points: dict[int, list[OrbitPoint]] = {b: [] for b in starts}
    for r in records:
        if isinstance(r, OrbitPoint):
            points[r.branch].append(r)
    return starts, points, ends


def test_symmetry_breaking_is_a_regular_point_of_the_half_period_map() -> None:
    # The centred cycle of SYMMETRY_BREAKER: z' = mu z linearised, mirrored by R = -I after
    # half a period: a multiplier -exp(pi mu) of H, through -1 at mu = 0 exactly.
    start = np.array([1.0, 0.0, 0.0])
    settings = OrbitSettings(ds=0.05, ds_max=0.05, max_points=80, mu_max=0.2)
    first = start_from_guess(SYMMETRY_BREAKER, [-0.31], 0, start, 2 * math.pi, -0.31,
                             second=(start, -0.26), state_scale=1.0, settings=settings)  # fmt: skip
    assert first.shooting.symmetric
    records = list(follow_tree(first, settings, switch="D"))
    starts, points, ends = _tree(records)
    symmetric = points[0]
    for p in symmetric:
        assert p.symmetric and p.half_multipliers is not None
        # -exp(pi mu) among the multipliers of H, exp(2 pi mu) among the full ones.
        assert np.min(np.abs(p.half_multipliers + math.exp(math.pi * p.value))) < 1e-7
        assert np.min(np.abs(p.multipliers - math.exp(2 * math.pi * p.value))) < 1e-7
    [d] = [p for p in symmetric if p.special is not None]
    assert d.special is not None and d.special.kind == SYMMETRY_BREAKING
    assert abs(d.value) < 1e-8 and d.special.precision <= 1e-7 and d.special.refined
    assert d.special.stable_before and not d.special.stable_after
    # Both asymmetric branches: one computed, one its mirror image; on them the cycle is
    # centred at z = +-sqrt(mu), period 2 pi, stable.
    children = [s for s in starts.values() if s.parent == 0]
    assert sorted(s.kind for s in children) == ["asymmetric", "mirror"]
    signs = []
    for child in children:
        branch = points[child.branch]
        assert len(branch) > 10
        assert ends[child.branch].reason in ("left the parameter range",
                                             "the mirror image of its branch")  # fmt: skip
        for p in branch:
            z = p.orbit[:, 2]
            assert np.ptp(z) < 1e-8  # z is constant on the orbit
            assert abs(abs(z[0]) - math.sqrt(p.value)) < 1e-7
            assert p.period == pytest.approx(2 * math.pi, rel=1e-9)
            assert p.stable and not p.symmetric
        signs.append(np.sign(branch[-1].orbit[0, 2]))
        assert branch[-1].value > 0.15
    assert sorted(signs) == [-1.0, 1.0]  # the two mirror images


MU2, MU3 = 0.2, 0.3


def test_a_period_doubling_cascade_is_followed_branch_by_branch() -> None:
    # CASCADE doubles its period exactly at mu = 0, MU2, MU3 (2 pi -> 4 pi -> 8 pi -> 16 pi).
    p = [-0.1, MU2, MU3]
    start = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    settings = OrbitSettings(ds=0.02, ds_max=0.05, max_points=400, mu_max=0.36)
    first = start_from_guess(CASCADE, p, 0, start, 2 * math.pi, -0.1, second=(start, -0.09),
                             state_scale=1.0, settings=settings)  # fmt: skip
    records = list(follow_tree(first, settings, switch="PD"))
    starts, points, _ = _tree(records)
    doublings = {}
    for branch_points in points.values():
        for q in branch_points:
            if q.special is not None and q.special.kind == PERIOD_DOUBLING:
                doublings[round(q.period / (2 * math.pi))] = q
    assert sorted(doublings) == [1, 2, 4]
    for period, expected in ((1, 0.0), (2, MU2), (4, MU3)):
        found = doublings[period]
        assert found.value == pytest.approx(expected, abs=1e-8)
        assert found.special is not None and found.special.refined
    # Each doubled branch starts at its doubling, with twice the period, and carries the
    # amplitude sqrt(mu - mu_k) of its new level.
    chain = [s for s in starts.values() if s.kind == "doubled"]
    assert len(chain) == 3
    for level, start_record in enumerate(chain, start=1):
        branch = points[start_record.branch]
        assert start_record.origin is not None
        assert branch[0].period == pytest.approx(2 * start_record.origin.period, rel=1e-9)
        threshold = (0.0, MU2, MU3)[level - 1]
        for q in branch:
            a, b = q.orbit[:, 2 * level], q.orbit[:, 2 * level + 1]
            assert np.hypot(a, b).mean() == pytest.approx(math.sqrt(q.value - threshold), rel=1e-6)
    assert max(q.value for q in points[chain[-1].branch]) > MU3


def test_grazing_is_located_on_the_smooth_side() -> None:
    # GRAZER's cycle has radius sqrt(mu) until it reaches the stops at |x| = eta.
    eta = 0.5
    p = [0.16, 400.0, eta]
    guess = np.array([0.4, 0.0])
    settings = OrbitSettings(ds=0.02, ds_max=0.05, max_points=60, mu_max=0.4)
    points = list(
        continue_orbits(GRAZER, p, 0, guess, 2 * math.pi, 0.16, second=(guess, 0.17),
                        state_scale=1.0, settings=settings)
    )  # fmt: skip
    grazing = [q for q in points if q.special is not None and q.special.kind == GRAZING]
    assert len(grazing) == 1
    g = grazing[0]
    assert g.special is not None and g.special.refined
    assert g.value == pytest.approx(eta**2, abs=1e-9)
    assert g.special.switching_function == 0 and g.special.extremum == "max"
    assert abs(g.switching_extrema[0, 0]) < 1e-9  # max x^2 - eta^2 over the orbit: it touches
    # Beyond it the cycle presses on the stops and is smaller than sqrt(mu).
    beyond = [q for q in points if q.value > eta**2 + 0.02]
    assert beyond and all(q.amplitudes[0] < math.sqrt(q.value) - 1e-4 for q in beyond)
    assert all(q.switching_extrema[0, 0] > 0 for q in beyond)


def test_unknown_switch_is_refused() -> None:
    start = np.array([1.0, 0.0, 0.0])
    settings = OrbitSettings()
    first = start_from_guess(SYMMETRY_BREAKER, [-0.31], 0, start, 2 * math.pi, -0.31,
                             state_scale=1.0, settings=settings)  # fmt: skip
    with pytest.raises(InputError, match="switch must be one of"):
        next(follow_tree(first, settings, switch="sideways"))
