"""Whether a cycle that few starts settled on attracts: its Floquet multipliers, by shooting.

A start that passes close to an unstable cycle lingers there, and where the cycle is only
weakly unstable (near a Hopf point or a fold of cycles) its points repeat to the tolerance of
the ensemble engine for a segment and more: it is told periodic. A cycle found by many starts
attracts them (an unstable one attracts a set of no volume); one found by a few is checked
(:func:`largest_multiplier`): its orbit is corrected by shooting from the start's end state
(:func:`bogie.dynamics.periodic.start_from_guess`, on the half-period map where it is
symmetric) and its nontrivial multipliers are those of the map's derivative.
:func:`confirmed` checks, on an executor, each cycle that at most ``CHECKED_SHARE`` of the
random starts (or one) settled on, and tells its starts unresolved where it is unstable (a
multiplier outside the unit circle): they are never counted as an attractor. Where attractors
are found one start after another (a basin image, row by row), :func:`unless_unstable` checks
each cycle new to them as it comes, and keeps the unstable ones apart (:class:`Unstable`).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from bogie.dynamics.classify import PERIODIC
from bogie.dynamics.ensemble import (
    UNRESOLVED,
    Attractor,
    EnsembleSpec,
    Settled,
    group_attractors,
    home,
    join,
)
from bogie.dynamics.executors import Executor, Task
from bogie.dynamics.integration import integrate
from bogie.dynamics.orbits import OrbitSettings
from bogie.dynamics.periodic import start_from_guess
from bogie.dynamics.shooting import nontrivial
from bogie.errors import ConvergenceError

CHECKED_SHARE = 0.01  # a cycle found by at most this share of the starts (or one) is checked
UNSTABLE_REASON = "lingered on an unstable cycle (largest multiplier {:.6g})"


def largest_multiplier(spec: EnsembleSpec, settled: Settled) -> float | None:
    """The largest modulus of the nontrivial Floquet multipliers (over the whole period) of the
    cycle ``settled`` (a periodic start) ended on: from its end state, a window's integration
    gives the period (the time of ``n1`` crossings of section 1) and a point on the orbit,
    which shooting corrects at the ensemble's parameters. None where there is no such guess or
    the shooting fails."""
    if settled.points is None:
        return None
    n1 = settled.points[0]
    run = integrate(
        spec.system,
        spec.parameters,
        settled.state,
        spec.window * spec.segment,
        section=spec.section,
        **spec.integrator,
    )
    first = run.crossings.section == 1
    times, states = run.crossings.t[first], run.crossings.y[first]
    if not run.success or len(times) <= n1:
        return None
    try:
        start = start_from_guess(
            spec.system,
            spec.parameters,
            0,
            states[0],
            float(times[n1] - times[0]),
            float(spec.parameters[0]),
            settings=OrbitSettings(),
        )
    except ConvergenceError:
        return None
    derivative = start.corrected.linearisation.map_derivative
    multipliers = nontrivial(np.linalg.eigvals(derivative).astype(np.complex128))
    if start.shooting.symmetric:  # (the half-period map's: the period's are their squares)
        multipliers = multipliers**2
    return float(np.max(np.abs(multipliers), initial=0.0))


def check_task(spec: EnsembleSpec, settled: Settled) -> Iterator[float | None]:
    """The executor's task: :func:`largest_multiplier`."""
    yield largest_multiplier(spec, settled)


def confirmed(
    executor: Executor, spec: EnsembleSpec, settled: Sequence[Settled], count: int
) -> tuple[list[Settled], list[Attractor]]:
    """``settled`` (the first ``count`` the random starts, the rest seeds), the starts on each
    cycle that at most ``CHECKED_SHARE`` of the random starts found, or one (seeds alone
    included), told unresolved where the cycle is unstable (:func:`largest_multiplier` above
    1; a cycle whose shooting fails is kept); and their attractors (grouped once more only
    where a start was told unresolved)."""
    groups = group_attractors(settled, spec.scale, spec.tolerance)
    few_starts = max(1.0, CHECKED_SHARE * count)
    few = [
        group
        for group in groups
        if group.kind == PERIODIC
        and sum(i < count for member in group.members for i in member) <= few_starts
    ]
    tasks = [Task(check_task, (spec, settled[group.members[0][0]])) for group in few]
    multipliers = dict(executor.stream(tasks))
    told = list(settled)
    unstable = [
        (group, largest)
        for index, group in enumerate(few)
        if (largest := multipliers[index]) is not None and largest > 1
    ]
    for group, largest in unstable:
        for i in (i for member in group.members for i in member):
            told[i] = replace(told[i], kind=UNRESOLVED, reason=UNSTABLE_REASON.format(largest))
    if unstable:
        groups = group_attractors(told, spec.scale, spec.tolerance)
    return told, groups


@dataclass
class Unstable:
    """The cycles found unstable so far, and the largest multiplier of each."""

    cycles: list[Attractor] = field(default_factory=list)
    multipliers: list[float] = field(default_factory=list)


def unless_unstable(
    spec: EnsembleSpec, one: Settled, index: int, groups: Sequence[Attractor], unstable: Unstable
) -> Settled:
    """Start ``index``, settled as ``one``, unresolved where it lies on an unstable cycle: one
    of ``unstable``'s, or one new to ``groups`` (the attractors found so far) that shooting
    finds unstable (it joins ``unstable``); else as it is."""
    scale, tolerance = spec.scale, spec.tolerance
    if one.kind != PERIODIC or home(groups, one, scale, tolerance) is not None:
        return one
    known = home(unstable.cycles, one, scale, tolerance)
    if known is not None:
        largest = unstable.multipliers[unstable.cycles.index(known[0])]
    else:
        found = largest_multiplier(spec, one)
        if found is None or found <= 1:
            return one
        largest = found
        join(unstable.cycles, one, index, scale, tolerance)
        unstable.multipliers.append(largest)
    return replace(one, kind=UNRESOLVED, reason=UNSTABLE_REASON.format(largest))
