"""The ensemble engine on systems whose basins are known: each start settles where the
analysis says it must, and the basin fractions of seeded uniform starts agree with the
analytic ones within three standard errors."""

from __future__ import annotations

import itertools
import math
from collections import Counter
from dataclasses import replace

import numpy as np
import pytest

from bogie.dynamics.analysis import record_attractor
from bogie.dynamics.classify import IRREGULAR, PERIODIC, STATIONARY
from bogie.dynamics.ensemble import (
    EARLY_REST,
    UNRESOLVED,
    EnsembleSpec,
    group_attractors,
    match_attractors,
    rest_decay,
    settle,
    settle_all,
    settle_many,
)
from bogie.dynamics.executors import ProcessExecutor, SerialExecutor
from bogie.dynamics.integration import Section
from bogie.errors import InputError
from tests.bogie.systems import HOPF_NORMAL_FORM, LORENZ, RINGS, SPIRAL, SYMMETRY_BREAKER

TIGHT = {"rtol": 1e-8, "atol": 1e-10}
TURN = 2 * math.pi  # the rings' period [s]


def rings_spec(box: float = 2.5) -> EnsembleSpec:
    return EnsembleSpec(
        RINGS,
        np.zeros(1),
        Section.zero_of(2, 1, side_index=0),
        (0, 1),
        np.array([box, box]),
        segment=TURN,
        budget=30 * TURN,
        integrator=TIGHT,
    )


def breaker_spec() -> EnsembleSpec:
    """The symmetry breaker with mu = 0.25 (an asymmetric pair of cycles)."""
    return EnsembleSpec(
        SYMMETRY_BREAKER,
        np.array([0.25]),
        Section.zero_of(3, 1, side_index=0),
        (0, 2),
        np.array([1.0, 1.0]),
        segment=TURN,
        budget=30 * TURN,
        integrator=TIGHT,
    )


def test_the_rings_basins_are_the_unit_disc_and_the_rest_of_the_plane() -> None:
    """r' = -r (r - 1)(r - 2): rest inside the unstable cycle r = 1, the cycle r = 2 outside.
    10^4 starts uniform in [-2.5, 2.5]^2: rest's fraction is pi / 25 within three standard
    errors, and every start ends on the side its radius says (but those within 1e-3 of the
    unstable cycle, which may be left unresolved)."""
    spec = rings_spec()
    starts = np.random.default_rng(7).uniform(-2.5, 2.5, (10_000, 2))
    settled = settle_many(spec, starts)
    radius = np.hypot(*starts.T)
    clear = np.abs(radius - 1) > 1e-3
    kinds = np.array([s.kind for s in settled])
    assert np.all(kinds[clear & (radius < 1)] == STATIONARY)
    assert np.all(kinds[clear & (radius > 1)] == PERIODIC)
    assert np.sum(kinds == UNRESOLVED) <= np.sum(~clear)

    groups = group_attractors(settled, spec.scale, spec.tolerance)
    assert [(g.kind, g.symmetric, len(g.members)) for g in groups] in (
        [(PERIODIC, True, 1), (STATIONARY, True, 1)],
        [(STATIONARY, True, 1), (PERIODIC, True, 1)],
    )
    rest = next(g for g in groups if g.kind == STATIONARY)
    cycle = next(g for g in groups if g.kind == PERIODIC)
    exact = math.pi / 25
    error = math.sqrt(exact * (1 - exact) / len(starts))
    assert abs(rest.count / len(starts) - exact) < 3 * error
    assert abs(cycle.count / len(starts) - (1 - exact)) < 3 * error
    np.testing.assert_allclose(cycle.amplitude, [2.0, 0.0], atol=1e-6)  # its point on y = 0
    assert np.max(np.abs(rest.fingerprints[0][0])) < spec.rest * 2.5


def test_a_mirror_pair_of_cycles_splits_the_starts_by_the_sign_of_z() -> None:
    """The symmetry breaker with mu = 0.25: the cycle of radius 1 about (z, 0) with z -> +-0.5,
    so a start goes to the member on the side of its z: one asymmetric pair of two members,
    each with half the starts within three standard errors, and each start on its own side."""
    spec = breaker_spec()
    starts = np.random.default_rng(3).uniform(-1, 1, (1000, 3))
    settled = settle_many(spec, starts)
    (pair,) = group_attractors(settled, spec.scale, spec.tolerance)
    assert pair.kind == PERIODIC and not pair.symmetric and len(pair.members) == 2
    for member in pair.members:
        sides = np.sign(starts[member, 2])
        assert np.all(sides == sides[0])
        z = settled[member[0]].state[2]
        assert z == pytest.approx(0.5 * sides[0], abs=1e-6)
        error = math.sqrt(0.25 / len(starts))
        assert abs(len(member) / len(starts) - 0.5) < 3 * error


def test_chaos_is_irregular_and_symmetric_and_what_has_not_settled_is_not_counted() -> None:
    """Lorenz (10, 28, 8/3), its section x = y split by the sign of x: starts on its
    attractor settle as one symmetric irregular attractor; with a budget of two segments
    nothing can be told and every start is unresolved, never irregular."""
    section = Section(np.array([1.0, -1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    parameters = np.array([10.0, 28.0, 8 / 3])
    spec = EnsembleSpec(
        LORENZ, parameters, section, (0, 2), np.array([20.0, 20.0]), 10.0, 200.0, integrator=TIGHT
    )
    starts = np.random.default_rng(5).uniform(-10, 10, (8, 3)) + np.array([0, 0, 25])
    settled = [settle(spec, y0) for y0 in starts]
    kinds = Counter(s.kind for s in settled)
    assert kinds[IRREGULAR] >= 6 and kinds[PERIODIC] == kinds[STATIONARY] == 0
    (chaos,) = group_attractors(settled, spec.scale, spec.tolerance)
    assert chaos.kind == IRREGULAR and chaos.symmetric

    short = EnsembleSpec(LORENZ, parameters, section, (0, 2), spec.scale, 1.0, 2.0)
    assert {settle(short, y0).kind for y0 in starts} == {UNRESOLVED}


def test_an_unstable_equilibrium_is_not_called_at_rest() -> None:
    """The Hopf normal form past its Hopf point: a start 1e-9 from the unstable origin is
    small for several segments, but growing: it settles on the cycle, not at rest."""
    mu = 0.5
    spec = EnsembleSpec(
        HOPF_NORMAL_FORM,
        np.array([mu, 1.0, -1.0]),
        Section.zero_of(2, 1, side_index=0),
        (0, 1),
        np.array([1.0, 1.0]),
        segment=TURN,
        budget=40 * TURN,
        integrator=TIGHT,
    )
    settled = settle(spec, np.array([1e-9, 0.0]))
    assert settled.kind == PERIODIC
    np.testing.assert_allclose(settled.section1[0, 0], math.sqrt(mu), rtol=1e-5)


def test_rest_is_told_early_where_the_motion_dies_out_as_the_linearisation_says() -> None:
    """The Hopf normal form before a subcritical Hopf point, r' = r (-1 + 4e4 r^2) (four turns
    a segment): the origin
    decays at rate 1, and an unstable cycle of radius r_u = 0.005 (below EARLY_REST of the
    scale) bounds its basin. Every start inside it is told at rest, those that reach the
    linear rate at the window's first look, before their peaks fall below ``rest``; no start
    outside it is (each grows, slowly at first, and blows up). Seeds are told by the plain
    rest test."""
    spec = EnsembleSpec(
        HOPF_NORMAL_FORM,
        np.array([-1.0, 8 * math.pi, 4e4]),
        Section.zero_of(2, 1, side_index=0),
        (0, 1),
        np.array([1.0, 1.0]),
        segment=1.0,
        budget=20.0,
        integrator=TIGHT,
    )
    assert rest_decay(spec) == pytest.approx(1.0)
    r_u = 0.005
    assert r_u < EARLY_REST * 1.0
    for radius in (0.3 * r_u, 0.9 * r_u, 0.99 * r_u, 1.01 * r_u, 1.1 * r_u, 2 * r_u):
        settled = settle(spec, np.array([radius, 0.0]))
        assert (settled.kind == STATIONARY) == (radius < r_u), (radius, settled)
    start = np.array([[0.3 * r_u, 0.0]])
    early, seeded = settle_all(SerialExecutor(), spec, start, seeds=start)
    assert early.time == spec.window * spec.segment
    assert 0.3 * r_u > spec.rest  # (the window's first peak: the plain rest test would go on)
    # A seed (the previous value's attractor) is told by the plain test: nearer the origin.
    assert seeded.kind == STATIONARY and seeded.time > early.time
    assert np.max(np.abs(seeded.state)) <= spec.rest


def test_a_slow_spiral_onto_a_cycle_is_not_taken_for_a_cycle_of_three_points() -> None:
    """The spiral: a cycle whose transverse returns turn by 120 degrees and shrink by 9 % every
    three periods. Over the first window the classifier sees three points that repeat (the
    trap is real); the engine waits until the gaps between them stop closing, and every start
    settles on the one cycle, of one point a section."""
    section = Section.zero_of(4, 1, side_index=0)
    parameters = np.array([0.005])
    spec = EnsembleSpec(
        SPIRAL, parameters, section, (0,), np.array([1.0]), 6 * TURN, 1200.0, integrator=TIGHT
    )
    for u in (0.008, 0.015, 0.02):
        start = np.array([1.0, 0.0, u, 0.0])
        first = record_attractor(
            SPIRAL,
            parameters,
            start,
            transient=0.0,
            record=18 * TURN,
            section=section,
            keep=(0,),
            sample_rate=None,
            **TIGHT,
        )
        assert first.classification.points == (3, 3)
        settled = settle(spec, start)
        assert (settled.kind, settled.points) == (PERIODIC, (1, 1))
        assert settled.section1[0, 0] == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("system", ["rings", "symmetry breaker"])
def test_starts_settled_together_settle_as_each_alone_bit_for_bit(system: str) -> None:
    """settle_many (the starts integrated together, a segment at a time, each leaving when
    told) against settle (one start, a segment a call): the same kind, time, end state,
    fingerprint and reason for every start, whichever others it was settled with."""
    if system == "rings":
        spec = rings_spec()
        starts = np.random.default_rng(5).uniform(-2.5, 2.5, (40, 2))
    else:
        spec = breaker_spec()
        starts = np.random.default_rng(5).uniform(-1.0, 1.0, (40, 3))
    together = settle_many(spec, starts)
    few = settle_many(spec, starts[::7])
    assert len({s.kind for s in together}) > 1 or system != "rings"
    for many, y0 in zip(together, starts, strict=True):
        alone = settle(spec, y0)
        assert (many.kind, many.time, many.reason) == (alone.kind, alone.time, alone.reason)
        assert many.state.tobytes() == alone.state.tobytes()
        assert many.section1.tobytes() == alone.section1.tobytes()
        assert many.section2.tobytes() == alone.section2.tobytes()
    for one, many in zip(few, together[::7], strict=True):
        assert one.state.tobytes() == many.state.tobytes()


def test_the_settled_starts_are_the_same_on_one_process_or_two() -> None:
    spec = rings_spec()
    starts = np.random.default_rng(11).uniform(-2.5, 2.5, (41, 2))
    serial = settle_all(SerialExecutor(), spec, starts)
    with ProcessExecutor(2) as pool:
        parallel = settle_all(pool, spec, starts)
    assert [s.kind for s in serial] == [s.kind for s in parallel]
    for a, b in zip(serial, parallel, strict=True):
        assert np.array_equal(a.state, b.state) and a.time == b.time


def test_names_follow_the_attractors_from_one_value_to_the_next() -> None:
    """The rings' basins do not depend on a parameter here; two looks at them, the starts in
    another order the second time: each attractor keeps its name, and a new one (the cycle of
    another system's radius) gets the next name."""
    spec = rings_spec()
    starts = np.random.default_rng(2).uniform(-2.5, 2.5, (30, 2))
    first = group_attractors([settle(spec, y0) for y0 in starts], spec.scale, spec.tolerance)
    names = (f"a{k}" for k in itertools.count(1))
    named = list(zip(match_attractors([], first, spec.scale, names), first, strict=True))
    second = group_attractors([settle(spec, y0) for y0 in starts[::-1]], spec.scale, spec.tolerance)
    again = match_attractors(named, second, spec.scale, names)
    assert {(n, a.kind) for n, a in named} == {
        (n, a.kind) for n, a in zip(again, second, strict=True)
    }
    cycle = next(a for a in first if a.kind == PERIODIC)
    one = next(s for s in (settle(spec, y0) for y0 in starts) if s.kind == PERIODIC)
    # The same kind of cycle with twice the radius: another attractor, the next name.
    doubled = replace(one, section1=2 * cycle.fingerprints[0][0], section2=2 * one.section2)
    grouped = group_attractors([doubled], spec.scale, spec.tolerance)
    assert match_attractors(named, grouped, spec.scale, names) == ["a3"]


def test_bad_settings_are_refused_with_their_names() -> None:
    spec = rings_spec()
    with pytest.raises(InputError, match="budget"):
        EnsembleSpec(RINGS, np.zeros(1), spec.section, (0, 1), spec.scale, 1.0, 0.5)
    with pytest.raises(InputError, match="scale"):
        EnsembleSpec(RINGS, np.zeros(1), spec.section, (0, 1), np.array([1.0]), 1.0, 2.0)
    with pytest.raises(InputError, match="symmetry"):
        EnsembleSpec(
            type(RINGS)(name="plain", state_names=("x", "y"), rhs=RINGS.rhs),
            np.zeros(1),
            spec.section,
            (0, 1),
            spec.scale,
            1.0,
            2.0,
        )
