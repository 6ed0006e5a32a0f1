"""Where many starts go: the ensemble engine behind attractor maps and basins (generic over
systems, pure functions, no I/O).

:func:`settle` integrates one start in segments of ``segment`` seconds and, after each, classifies
the crossings of its last ``window`` segments on the section pair as a sweep does
(:func:`bogie.dynamics.classify.classify_sections`). It stops as soon as the motion is told:

- **stationary**: at rest (its peaks below ``rest`` of the scale, per kept component, and not
  growing over the window), or dying out as the linearisation says rest does (its peaks below
  ``early_rest`` of the scale and, from each segment of the window to the next, shrinking at
  ``RATE_SHARE`` of the slowest decay rate of the stable origin or faster: :func:`rest_decay`),
  or still dying out when the budget ends;
- **periodic**: the crossings repeat and, a segment later, still do: the points moved by at
  most half the classifier's tolerance, and for a period of several points the gaps between
  them did not close (a start spiralling slowly onto a cycle looks for a while like a cycle of
  three points, or of twice the points); their latest period is the attractor's fingerprint;
- **irregular**: at the end of the budget, not periodic, and its cloud on the sections has the
  same centre and spread in both halves of the last window (a two-sample test, the one the
  classifier uses for the symmetry of chaos): a settled irregular attractor;
- **unresolved**: otherwise (still growing, still drifting, a cycle seen once and not
  confirmed, or the integration failed), said so and never counted as an attractor.

A chaotic transient that outlasts the budget is taken for irregular motion: no finite budget
tells the two apart.

So a start that falls on a cycle costs a few periods, not a fixed transient: early stop on
recurrence is the engine's gain over a loop of fixed-length integrations. :func:`settle_many`
settles many starts together: those not yet told are integrated a segment at a time in one
compiled call (:func:`bogie.dynamics.integration.integrate_many`), each with its own step size
(carried from segment to segment) and section crossings, and each leaves once told; every
start's result is the one :func:`settle`, the one-start reference, gives it. :func:`settle_all`
settles many starts on an executor, in contiguous chunks, one per worker, and the previous
parameter value's attractors as seeds (with the plain rest test).

:func:`group_attractors` joins the settled starts into attractors: the same kind and period,
their fingerprints within ``tolerance`` of their amplitude; a fingerprint whose mirror image
(through the system's symmetry) is another's joins it as the second member of an asymmetric pair.
:func:`match_attractors` carries the attractors' names from one parameter value to the next.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bogie.dynamics.analysis import amplitude_growth
from bogie.dynamics.classify import (
    IRREGULAR,
    PERIODIC,
    STATIONARY,
    TRANSIENT,
    Classification,
    ClassifyOptions,
    classify_sections,
    cloud_excess,
    hausdorff,
)
from bogie.dynamics.executors import Executor, Task
from bogie.dynamics.integration import Section, Trajectory, integrate, integrate_many
from bogie.dynamics.system import System
from bogie.errors import InputError

UNRESOLVED = "unresolved"
KINDS = (STATIONARY, PERIODIC, IRREGULAR)  # the attractors' kinds (unresolved is none)
WINDOW = 3  # segments classified together, by default
SPREAD_TOL = 0.01  # change of a cycle's inner gaps over a segment that still counts as settled
# A start told at rest before its peaks fall below ``rest``: below ``early_rest`` of the scale
# (by default this), where its peaks shrink from segment to segment at least at this share of
# the origin's slowest linear decay rate. Near a small unstable cycle (a subcritical Hopf
# point) motion drifts slowly, away from it outside, so a start decaying at the linear rate is
# inside the basin of rest.
EARLY_REST = 1e-2
RATE_SHARE = 0.5


@dataclass(frozen=True)
class EnsembleSpec:
    """How each start is settled (picklable: sent to worker processes). ``scale`` (per kept
    component, in its unit) measures the fingerprints of states at rest, e.g. the disturbance
    box's half-widths."""

    system: System
    parameters: NDArray[np.float64]
    section: Section
    keep: tuple[int, ...]
    scale: NDArray[np.float64]  # (len(keep),)
    segment: float  # [s] integrated between two looks at the motion
    budget: float  # [s] at most per start
    window: int = WINDOW  # segments classified together
    rest: float = 1e-3  # peaks below this fraction of scale: at rest
    early_rest: float = EARLY_REST  # below this, dying out at the linear rate: at rest (0: off)
    tolerance: float = 0.05  # fingerprints this close (relative to their size) are one attractor
    integrator: dict[str, Any] = field(default_factory=dict)  # options of integrate()
    classify: ClassifyOptions = field(default_factory=ClassifyOptions)

    def __post_init__(self) -> None:
        n = self.system.dimension
        if self.system.symmetry is None:
            raise InputError(f"system {self.system.name!r} has no symmetry map for R(Sigma2)")
        if not self.keep or any(not 0 <= k < n for k in self.keep):
            raise InputError(f"keep must name state components in [0, {n}); got {self.keep}")
        if np.shape(self.scale) != (len(self.keep),) or not np.all(np.asarray(self.scale) > 0):
            raise InputError(f"scale must be {len(self.keep)} positive numbers; got {self.scale}")
        if not (math.isfinite(self.segment) and self.segment > 0):
            raise InputError(f"segment must be finite and > 0 s; got {self.segment!r}")
        if not (math.isfinite(self.budget) and self.budget >= self.segment):
            raise InputError(
                f"budget must be finite and at least one segment ({self.segment} s); "
                f"got {self.budget!r}"
            )
        if self.window < 2:
            raise InputError(f"window must be at least 2 segments; got {self.window}")
        if not 0 <= self.early_rest <= 1:
            raise InputError(f"early_rest must be in [0, 1]; got {self.early_rest!r}")


@dataclass(frozen=True)
class Settled:
    """Where one start went. ``section1`` and ``section2`` (the latter through the symmetry
    map, columns in ``keep`` order) are the fingerprint: one period of a cycle, the last
    window's cloud of irregular motion, the end state for rest (both). ``time``: the seconds
    integrated; ``reason``: why a start is unresolved ("" otherwise)."""

    kind: str  # STATIONARY, PERIODIC, IRREGULAR or UNRESOLVED
    classification: Classification | None
    section1: NDArray[np.float64]
    section2: NDArray[np.float64]
    state: NDArray[np.float64]  # the end state
    time: float
    reason: str = ""

    @property
    def points(self) -> tuple[int, int] | None:
        return None if self.classification is None else self.classification.points


def settle(spec: EnsembleSpec, y0: NDArray[np.float64]) -> Settled:
    """Integrate from ``y0`` until its motion is told, or for ``spec.budget`` seconds: one
    start alone, a segment a call (the reference :func:`settle_many` is checked against)."""
    watch = _Watch(spec, y0, rest_decay(spec))
    while True:
        run = integrate(
            spec.system,
            spec.parameters,
            watch.state,
            watch.length,
            section=spec.section,
            first_step=watch.step or None,
            **spec.integrator,
        )
        told = watch.look(run)
        if told is not None:
            return told


def settle_many(spec: EnsembleSpec, starts: NDArray[np.float64]) -> list[Settled]:
    """:func:`settle` for each row of ``starts``, the starts not yet told integrated together,
    a segment at a time, in one compiled call (:func:`integrate_many`); each start is looked
    at after each segment and leaves as soon as it is told. Each start's result is the one
    :func:`settle` gives it, bit for bit."""
    decay = rest_decay(spec)
    watches = [_Watch(spec, y0, decay) for y0 in starts]
    told: list[Settled | None] = [None] * len(watches)
    going = list(range(len(watches)))
    while going:
        # (all started together and each segment is as long for all: one length)
        runs = integrate_many(
            spec.system,
            spec.parameters,
            np.array([watches[i].state for i in going]),
            watches[going[0]].length,
            first_steps=[watches[i].step for i in going],
            section=spec.section,
            **spec.integrator,
        )
        for i, run in zip(going, runs, strict=True):
            told[i] = watches[i].look(run)
        going = [i for i in going if told[i] is None]
    return [one for one in told if one is not None]


def rest_decay(spec: EnsembleSpec) -> float | None:
    """[1/s] How fast motion dies out at the origin: minus the largest real part of the
    eigenvalues of the Jacobian there, where the origin is an equilibrium (its field negligible
    against the Jacobian's at the scale's size) and linearly stable; else None (rest is then
    told by ``rest`` alone)."""
    system, p = spec.system, spec.parameters
    if system.jacobian is None:
        return None
    origin = np.zeros(system.dimension)
    jacobian = system.evaluate_jacobian(origin, p)
    size = float(np.max(np.abs(jacobian))) * float(np.max(spec.scale))
    if not np.all(np.abs(system.evaluate(origin, p)) <= 1e-12 * size):
        return None
    rate = -float(np.max(np.linalg.eigvals(jacobian).real))
    return rate if math.isfinite(rate) and rate > 0 else None


class _Watch:
    """One start being settled: its state, its step size, and its crossings and peaks over the
    last window of segments, looked at after each segment (:meth:`look`). ``decay``: the
    origin's :func:`rest_decay`."""

    def __init__(self, spec: EnsembleSpec, y0: NDArray[np.float64], decay: float | None) -> None:
        self.spec = spec
        self.decay = decay
        self.columns = list(spec.keep)
        self.R = np.asarray(spec.system.symmetry)
        self.scale = np.asarray(spec.scale, dtype=np.float64)
        self.state = np.array(y0, dtype=np.float64)
        self.step = 0.0  # [s] the next segment's first step (0: the integrator's own start)
        self.elapsed = 0.0
        self.times: list[NDArray[np.float64]] = []
        self.points: list[NDArray[np.float64]] = []
        self.labels: list[NDArray[np.int8]] = []
        self.peaks: list[NDArray[np.float64]] = []
        self.classification: Classification | None = None  # the last look's
        self.first, self.second = _empty(len(self.columns))  # the last look's sections
        # A cycle counts once its points a segment apart (in one window, or on two looks in a
        # row) have moved by at most half the classifier's tolerance: a start still converging
        # onto a cycle through alternating returns can look once like one of twice its period,
        # and one leaving an unstable cycle slowly like that cycle (its points drift, an
        # attracting cycle's converge).
        self.candidate: Settled | None = None

    @property
    def length(self) -> float:
        """[s] the next segment: ``segment``, or what is left of the budget."""
        return min(self.spec.segment, self.spec.budget - self.elapsed)

    def look(self, run: Trajectory) -> Settled | None:
        """Take the next segment's integration ``run``: where the start went once its motion
        is told or the budget is spent, else None."""
        spec, columns = self.spec, self.columns
        if not run.success:
            return Settled(
                UNRESOLVED, None, *_empty(len(columns)), self.state, self.elapsed, run.message
            )
        crossings = run.crossings
        self.times.append(crossings.t + self.elapsed)
        self.points.append(crossings.y)
        self.labels.append(crossings.section)
        self.peaks.append(run.amplitudes[columns])
        self.state, self.step = run.y_final, run.last_step
        self.elapsed += self.length
        for kept in (self.times, self.points, self.labels, self.peaks):
            del kept[: -spec.window]
        told = self._told() if len(self.times) == spec.window else None
        if told is None and self.elapsed >= spec.budget * (1 - 1e-12):
            return self._at_budget()
        return told

    def _told(self) -> Settled | None:
        spec, columns, R = self.spec, self.columns, self.R
        state, elapsed = self.state, self.elapsed
        t = np.concatenate(self.times)
        y, order = np.concatenate(self.points), np.concatenate(self.labels)
        top = np.max(self.peaks, axis=0)
        if self._resting(top):
            return _at_rest(None, state, columns, R, elapsed)
        on1 = order == 1
        first, second = y[on1][:, columns], (y[~on1] @ R.T)[:, columns]
        start = t[0] if t.size else 0.0
        growth = amplitude_growth(t - start, y[:, columns], t[-1] - start) if t.size else 1.0
        classification = classify_sections(
            first, second, top, spec.classify, growth=growth, order=order
        )
        self.classification, self.first, self.second = classification, first, second
        if classification.kind == PERIODIC and classification.points is not None:
            n1, n2 = classification.points
            found = Settled(PERIODIC, classification, first[-n1:], second[-n2:], state, elapsed)
            # (the period a segment earlier, where the window holds it: the same look twice)
            earlier = t <= elapsed - spec.segment
            before = y[earlier & on1][-n1:, columns], (y[earlier & ~on1] @ R.T)[-n2:, columns]
            if len(before[0]) == n1 and len(before[1]) == n2:
                self.candidate = Settled(PERIODIC, classification, *before, state, elapsed)
            if self.candidate is not None and _same(self.candidate, found, spec):
                return found
            self.candidate = found
        else:
            self.candidate = None
        return None

    def _resting(self, top: NDArray[np.float64]) -> bool:
        """Whether the window's peaks say rest: small and not growing (an unstable
        equilibrium's neighbourhood is small too), or below ``early_rest`` and shrinking from
        segment to segment as fast as ``RATE_SHARE`` of the linear decay or faster."""
        spec, scale, peaks = self.spec, self.scale, np.array(self.peaks)
        if np.all(top <= spec.rest * scale) and np.all(peaks[-1] <= peaks[0]):
            return True
        if self.decay is None or not np.all(peaks[-1] <= spec.early_rest * scale):
            return False
        shrink = math.exp(-RATE_SHARE * self.decay * spec.segment)
        return bool(np.all(peaks[1:] <= shrink * peaks[:-1]))

    def _at_budget(self) -> Settled:
        """Where the start went when the budget ended untold."""
        columns, state, elapsed = self.columns, self.state, self.elapsed
        classification = self.classification
        if classification is None:
            reason = f"the budget ended before a look at {self.spec.window} segments"
            return Settled(UNRESOLVED, None, *_empty(len(columns)), state, elapsed, reason)
        first, second = self.first, self.second
        if self.candidate is not None:  # a cycle seen once, not twice, when the budget ended
            reason = "a cycle seen once, not confirmed"
            return Settled(UNRESOLVED, classification, first, second, state, elapsed, reason)
        if classification.kind == STATIONARY:  # still dying out when the budget ended
            return _at_rest(classification, state, columns, self.R, elapsed)
        if classification.kind == IRREGULAR and _steady_cloud(first, second, self.spec.classify):
            return Settled(IRREGULAR, classification, first, second, state, elapsed)
        reason = "still growing" if classification.kind == TRANSIENT else "not settled"
        return Settled(UNRESOLVED, classification, first, second, state, elapsed, reason)


def _at_rest(
    classification: Classification | None,
    state: NDArray[np.float64],
    columns: list[int],
    R: NDArray[np.float64],
    elapsed: float,
) -> Settled:
    """Rest, its fingerprint the end state (and its mirror image)."""
    return Settled(
        STATIONARY, classification, state[columns][None], (R @ state)[columns][None], state, elapsed
    )


def _same(a: Settled, b: Settled, spec: EnsembleSpec) -> bool:
    """Whether the cycle ``b`` is ``a`` a segment later: the same period, its points moved by
    at most half the classifier's tolerance, and, for a period of several points, the gaps
    between each point and its shift by every smaller period dividing it changed by at most
    ``SPREAD_TOL`` of themselves. A start converging slowly onto a cycle whose multipliers
    turn by a third of a revolution looks like a cycle of three points, and one converging
    onto a cycle of three points through alternating returns like a cycle of six: their
    points close in on the smaller period's, by a few per cent a second."""
    fingerprints = (a.section1, a.section2), (b.section1, b.section2)
    if a.points != b.points:
        return False
    if distance(*fingerprints, PERIODIC, np.asarray(spec.scale)) > spec.classify.cluster_tol / 2:
        return False
    for before, after in zip(fingerprints[0], fingerprints[1], strict=True):
        for was, now in zip(_shift_gaps(before), _shift_gaps(after), strict=True):
            if abs(now - was) > SPREAD_TOL * max(was, now):
                return False
    return True


def _shift_gaps(points: NDArray[np.float64]) -> list[float]:
    """For each smaller period d dividing the cycle's number of points, the mean distance of
    each point from the one d later (cyclically; max norm)."""
    count = len(points)
    return [
        float(np.mean(np.max(np.abs(np.roll(points, -d, axis=0) - points), axis=1)))
        for d in range(1, count)
        if count % d == 0
    ]


def _empty(width: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return np.zeros((0, width)), np.zeros((0, width))


def _steady_cloud(
    first: NDArray[np.float64], second: NDArray[np.float64], options: ClassifyOptions
) -> bool:
    """Whether the cloud of the window's first half has the centre and spread of its second
    half (each section on its own, to ``cloud_symmetry_tol`` of the amplitude beyond three
    standard errors): the motion has settled on an irregular attractor."""
    for cloud in (first, second):
        if len(cloud) < 8:
            return False
        early, late = np.array_split(cloud, 2)
        if _cloud_gap(early, late) > options.cloud_symmetry_tol:
            return False
    return True


def _cloud_gap(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """The classifier's two-sample gap of centres and spreads (:func:`cloud_excess`),
    relative to the clouds' amplitude (0: one cloud)."""
    amplitude = max(float(np.max(np.abs(a))), float(np.max(np.abs(b))), 1e-300)
    return cloud_excess(a, b) / amplitude


def settle_task(spec: EnsembleSpec, starts: NDArray[np.float64]) -> Iterator[Settled]:
    """The executor's task: each start settled (together, :func:`settle_many`), in order."""
    yield from settle_many(spec, starts)


def settle_all(
    executor: Executor,
    spec: EnsembleSpec,
    starts: NDArray[np.float64],
    seeds: NDArray[np.float64] | None = None,
) -> list[Settled]:
    """Every start settled, in the order of ``starts``, then each of ``seeds`` (the previous
    parameter value's attractors), these with the plain rest test alone (``early_rest`` 0):
    a seed at rest ends nearer the origin than a start told early, and so stays in the basin
    of rest as it shrinks toward a Hopf point. In contiguous chunks, one per worker, and the
    seeds' (each start alone decides its end, so the result is the same on any number of
    workers)."""
    chunks = [c for c in np.array_split(starts, max(executor.workers, 1)) if len(c)]
    tasks = [Task(settle_task, (spec, chunk)) for chunk in chunks]
    if seeds is not None and len(seeds):
        tasks.append(Task(settle_task, (replace(spec, early_rest=0.0), seeds)))
    found: list[list[Settled]] = [[] for _ in tasks]
    for index, settled in executor.stream(tasks):
        found[index].append(settled)
    return list(itertools.chain.from_iterable(found))


@dataclass
class Attractor:
    """Starts that settled on one attractor, or on either member of a mirror pair.
    ``members[k]`` lists the indices (into the grouped sequence) of the starts on member k;
    ``fingerprints[k]`` is member k's (section 1, mirrored section 2)."""

    kind: str
    points: tuple[int, int] | None
    symmetric: bool
    fingerprints: list[tuple[NDArray[np.float64], NDArray[np.float64]]]
    members: list[list[int]]
    states: list[NDArray[np.float64]]  # an end state on each member

    @property
    def count(self) -> int:
        return sum(len(m) for m in self.members)

    @property
    def amplitude(self) -> NDArray[np.float64]:
        """Largest |point| per kept component over both sections (the end state at rest)."""
        s1, s2 = self.fingerprints[0]
        return np.max(np.abs(np.concatenate([s1, s2])), axis=0)


def distance(
    a: tuple[NDArray[np.float64], NDArray[np.float64]],
    b: tuple[NDArray[np.float64], NDArray[np.float64]],
    kind: str,
    scale: NDArray[np.float64],
) -> float:
    """How far fingerprint ``b`` lies from ``a`` (both of one kind), in units of their
    amplitude (floored at ``scale`` for rest, whose amplitude is nearly zero): Hausdorff
    distances of the cycles' points, the cloud test for irregular motion, the end states'
    distance for rest."""
    if kind == IRREGULAR:
        return max(_cloud_gap(a[0], b[0]), _cloud_gap(a[1], b[1]))
    size = np.max(np.abs(np.concatenate([*a, *b])), axis=0)
    # (a component far smaller than the others, e.g. the one the section zeroes, is measured
    # at 1e-3 of the largest, as the classifier measures it)
    size = np.maximum(size, scale if kind == STATIONARY else 1e-3 * size.max())
    size = np.maximum(size, 1e-300)
    return max(hausdorff(a[0] / size, b[0] / size), hausdorff(a[1] / size, b[1] / size))


def _mirror(
    fingerprint: tuple[NDArray[np.float64], NDArray[np.float64]],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The mirror image's fingerprint: its section 1 is this one's mirrored section 2."""
    return fingerprint[1], fingerprint[0]


def group_attractors(
    settled: Sequence[Settled], scale: NDArray[np.float64], tolerance: float
) -> list[Attractor]:
    """The attractors the settled starts fell on, in the order first met; unresolved starts
    are left out (:func:`join`, start by start)."""
    groups: list[Attractor] = []
    for index, one in enumerate(settled):
        join(groups, one, index, scale, tolerance)
    return groups


def join(
    groups: list[Attractor],
    one: Settled,
    index: int,
    scale: NDArray[np.float64],
    tolerance: float,
) -> Attractor | None:
    """Put start ``index``, settled as ``one``, with its attractor among ``groups`` (a new
    one appended where none is its own, :func:`home`), and return that attractor (None:
    unresolved). An attractor is symmetric where its fingerprint is its own mirror image.
    Rest keeps the fingerprint and end state of its start nearest the origin."""
    if one.kind == UNRESOLVED:
        return None
    fingerprint = (one.section1, one.section2)
    found = home(groups, one, scale, tolerance)
    if found is None:
        symmetric = distance(fingerprint, _mirror(fingerprint), one.kind, scale) <= tolerance
        groups.append(
            Attractor(one.kind, _points(one), symmetric, [fingerprint], [[index]], [one.state])
        )
        return groups[-1]
    group, member = found
    if member == 1 and len(group.members) == 1:  # (the pair's second member, first met)
        group.fingerprints.append(fingerprint)
        group.members.append([])
        group.states.append(one.state)
    group.members[member].append(index)
    if (
        member == 0
        and one.kind == STATIONARY
        and _size(one.section1, scale) < _size(group.fingerprints[0][0], scale)
    ):  # (rest is kept by its start nearest the equilibrium: the best seed onward)
        group.fingerprints[0], group.states[0] = fingerprint, one.state
    return group


def home(
    groups: Sequence[Attractor], one: Settled, scale: NDArray[np.float64], tolerance: float
) -> tuple[Attractor, int] | None:
    """The attractor among ``groups`` that ``one`` (settled, not unresolved) lies on, and
    which member: 0 where its fingerprint is within ``tolerance`` of the group's first
    member's, 1 where it is within ``tolerance`` of that one's mirror image (an asymmetric
    pair's second member); None where it lies on none."""
    fingerprint = (one.section1, one.section2)
    for group in groups:
        if group.kind != one.kind or group.points != _points(one):
            continue
        if distance(group.fingerprints[0], fingerprint, one.kind, scale) <= tolerance:
            return group, 0
        mirrored = distance(_mirror(group.fingerprints[0]), fingerprint, one.kind, scale)
        if not group.symmetric and mirrored <= tolerance:
            return group, 1
    return None


def _size(points: NDArray[np.float64], scale: NDArray[np.float64]) -> float:
    return float(np.max(np.abs(points) / scale))


def _points(one: Settled) -> tuple[int, int] | None:
    return one.points if one.kind == PERIODIC else None


def match_attractors(
    previous: Sequence[tuple[str, Attractor]],
    current: Sequence[Attractor],
    scale: NDArray[np.float64],
    names: Iterator[str],
    tolerance: float = 0.25,
) -> list[str]:
    """A name for each of ``current``: that of the nearest attractor of ``previous`` (pairs
    of a name and an attractor at the previous parameter value) of the same kind, period and
    symmetry within ``tolerance`` (looser than the grouping's: the parameter moved), each name
    given once; else the next of ``names``."""
    candidates: list[tuple[float, int, int]] = []
    for i, now in enumerate(current):
        for j, (_, before) in enumerate(previous):
            if (now.kind, now.points, now.symmetric) != (
                before.kind,
                before.points,
                before.symmetric,
            ):
                continue
            gap = min(
                distance(before.fingerprints[0], f, now.kind, scale)
                for f in (now.fingerprints[0], _mirror(now.fingerprints[0]))
            )
            if gap <= tolerance:
                candidates.append((gap, i, j))
    chosen: dict[int, str] = {}
    taken: set[int] = set()
    for _, i, j in sorted(candidates):
        if i not in chosen and j not in taken:
            chosen[i] = previous[j][0]
            taken.add(j)
    return [chosen[i] if i in chosen else next(names) for i in range(len(current))]
