"""Classification of an attractor from its points on a section pair (pure functions, no I/O).

Given the points of the recorded motion on section 1 and the mirror images ``R(p)`` of its points
on section 2 (for the bogie: Sigma1 and R(Sigma2), ``R: y -> -y``), decide

- **stationary**: the motion has died out (amplitude below ``stationary_tol`` and not growing)
  or is dying out (its amplitude fell by more than the factor ``settle_ratio`` over the
  recording), or no longer crosses the sections;
- **transient**: the motion has not settled: its amplitude grew by more than ``settle_ratio``
  over the recording (for example a small perturbation of an unstable equilibrium), and is
  above ``noise_floor`` (below it, at the integrator's absolute tolerance, growth is noise);
- **periodic** with ``n1``/``n2`` points per section: the sequence of crossings, in time order,
  repeats after ``n1`` crossings of section 1 and ``n2`` of section 2 (one period of the
  motion, so both counts belong to the same period), point by point within ``cluster_tol``
  (relative to the amplitude), at most ``max_period`` points per section, over the last half of
  the recording and at least ``min_repeats`` periods; or it is settling onto such an orbit (its
  returns miss by a factor ``settle_ratio`` less in the second half of the recording than in
  the first). Comparing each point with its own return, not with its neighbours, tells apart
  the points of long periods however close they lie;
- **irregular**: quasi-periodic or chaotic (no small ``n``);

and whether the attractor is **symmetric** (it is its own mirror image): for periodic motion the
cluster centres of section 1 and of R(section 2) coincide (Hausdorff distance below
``symmetry_tol`` of the amplitude); for irregular motion the two clouds have the same centre and
spread per component (to ``cloud_symmetry_tol`` of the amplitude beyond three standard errors),
a statistical test, since two samples of one chaotic set never coincide point by point.

All distances are measured on points divided by ``scale`` (one number per component: the
amplitude of the motion, floored at 1e-3 of the largest), so the tolerances are dimensionless.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.errors import InputError

STATIONARY = "stationary"
PERIODIC = "periodic"
IRREGULAR = "irregular"
TRANSIENT = "transient"


@dataclass(frozen=True)
class ClassifyOptions:
    """Thresholds of :func:`classify_sections` (validated on construction)."""

    stationary_tol: float = 1e-6  # amplitude (units of the components) below which it is at rest
    cluster_tol: float = 2e-3  # distance of a point from its return after a period / amplitude
    max_period: int = 16  # largest number of points per section reported as periodic
    min_repeats: int = 2  # visits of each cluster needed to call the motion periodic
    symmetry_tol: float = 1e-2  # Hausdorff distance of the periodic point sets / amplitude
    cloud_symmetry_tol: float = 0.1  # distance of irregular clouds' centres and spreads / amplitude
    settle_ratio: float = 2.0  # amplitude change (last third / first third) that means unsettled
    noise_floor: float = 1e-9  # amplitude below which growth is not judged (integration noise)

    def __post_init__(self) -> None:
        for name in (
            "stationary_tol",
            "cluster_tol",
            "symmetry_tol",
            "cloud_symmetry_tol",
            "settle_ratio",
            "noise_floor",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be finite and > 0; got {name}={value!r}")
        if self.max_period < 1 or self.min_repeats < 1:
            raise InputError(
                f"max_period and min_repeats must be >= 1; got {self.max_period}, "
                f"{self.min_repeats}"
            )

    @classmethod
    def from_values(cls, values: Mapping[str, float]) -> ClassifyOptions:
        """Thresholds by name (numbers; the counts must be whole) over the defaults; raises
        InputError naming an unknown or a bad one."""
        types = {f.name: str(f.type) for f in fields(cls)}
        unknown = sorted(set(values) - set(types))
        if unknown:
            raise InputError(f"unknown classify options {unknown}; known: {', '.join(types)}")
        options: dict[str, Any] = {}
        for name, value in values.items():
            if types[name] == "int":
                if not float(value).is_integer():
                    raise InputError(f"classify option {name} must be an integer; got {value}")
                value = int(value)
            options[name] = value
        return cls(**options)


@dataclass(frozen=True)
class Classification:
    """What the motion at one parameter value is."""

    kind: str  # "stationary", "transient", "periodic" or "irregular"
    points: tuple[int, int] | None  # periodic: distinct points on section 1 and section 2
    symmetric: bool | None  # None where it cannot be told (no points)
    asymmetry: float  # the distance the symmetry decision compared with its tolerance
    amplitude: float  # largest |component| / the scale it was measured in

    @property
    def label(self) -> str:
        if self.kind == PERIODIC and self.points is not None:
            text = f"periodic {self.points[0]}/{self.points[1]}"
        else:
            text = self.kind
        if self.kind == TRANSIENT:
            return "transient (growing)"
        if self.symmetric is None or self.kind == STATIONARY:
            return text
        return f"{text}, {'symmetric' if self.symmetric else 'asymmetric'}"

    def as_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["points"] = list(self.points) if self.points is not None else None
        # JSON has no infinity: point sets too unequal to compare read as null.
        data["asymmetry"] = self.asymmetry if math.isfinite(self.asymmetry) else None
        data["label"] = self.label
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Classification:
        """The inverse of :meth:`as_dict` (its ``label`` is derived, not read)."""
        return cls(
            kind=data["kind"],
            points=tuple(data["points"]) if data["points"] is not None else None,
            symmetric=data["symmetric"],
            asymmetry=math.inf if data["asymmetry"] is None else float(data["asymmetry"]),
            amplitude=float(data["amplitude"]),
        )


def hausdorff(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """The Hausdorff distance of two point sets (k, d) in the max norm: 0 for two empty sets,
    infinite for one empty and one not."""
    if len(a) == 0 or len(b) == 0:
        return 0.0 if len(a) == len(b) else math.inf
    distances = np.max(np.abs(a[:, None, :] - b[None, :, :]), axis=2)
    return float(max(distances.min(axis=1).max(), distances.min(axis=0).max()))


def cloud_excess(first: NDArray[np.float64], second: NDArray[np.float64]) -> float:
    """How far two clouds' centres and spreads differ, per component, beyond three standard
    errors of the difference (0: they may be samples of one set), the largest over the
    components, in the points' units."""
    k1, k2 = len(first), len(second)
    s1, s2 = first.std(axis=0), second.std(axis=0)
    mean_gap = np.abs(first.mean(axis=0) - second.mean(axis=0))
    spread_gap = np.abs(s1 - s2)
    mean_error = np.sqrt(s1**2 / k1 + s2**2 / k2)
    spread_error = np.sqrt(s1**2 / (2 * k1) + s2**2 / (2 * k2))
    excess = max(
        float(np.max(mean_gap - 3 * mean_error)), float(np.max(spread_gap - 3 * spread_error))
    )
    return max(0.0, excess)


def classify_sections(
    section1: ArrayLike,
    mirrored_section2: ArrayLike,
    scale: ArrayLike,
    options: ClassifyOptions | None = None,
    growth: float = 1.0,
    order: ArrayLike | None = None,
) -> Classification:
    """Classify from the points on section 1 (k1, d) and the R-images of those on section 2
    (k2, d), each in time order. ``scale`` (scalar or (d,)) is the amplitude of the motion per
    component; the motion is stationary where it is below ``options.stationary_tol``.
    ``growth`` is the ratio of the amplitude late in the recording to that early in it (1:
    settled). ``order`` (k1 + k2,): the section (1 or 2) of every crossing in time order, so
    that a period counts the crossings of both sections in the same time; without it each
    section's period is found on its own."""
    options = options or ClassifyOptions()
    first = np.asarray(section1, dtype=np.float64)
    second = np.asarray(mirrored_section2, dtype=np.float64)
    if first.ndim != 2 or second.ndim != 2 or first.shape[1] != second.shape[1]:
        raise InputError(
            f"section point sets must be (k, d) arrays of one width d; got {first.shape} and "
            f"{second.shape}"
        )
    scales = np.broadcast_to(np.asarray(scale, dtype=np.float64), (first.shape[1],))
    amplitude = float(np.max(scales)) if scales.size else 0.0
    if growth > options.settle_ratio and amplitude > options.noise_floor:
        return Classification(TRANSIENT, None, None, 0.0, amplitude)
    decaying = growth < 1.0 / options.settle_ratio
    if amplitude < options.stationary_tol or decaying or (len(first) + len(second)) < 2:
        return Classification(STATIONARY, None, None, 0.0, amplitude)

    # A component far smaller than the others (a mode at rest) is measured at 1e-3 of the
    # largest amplitude, so that its noise does not split periods.
    safe = np.maximum(scales, 1e-3 * amplitude)
    first, second = first / safe, second / safe
    # (compiled: imported here, so that importing the classifier's names imports no numba)
    from bogie.dynamics import periods

    found: tuple[int, int] | None
    rules = options.max_period, options.min_repeats, options.cluster_tol, options.settle_ratio
    if order is None:  # no interleaving given: each section's sequence on its own
        n1, n2 = periods.period(first, *rules), periods.period(second, *rules)
        found = None if -1 in (n1, n2) else (n1, n2)
    else:
        points, labels = _interleaved(first, second, np.asarray(order))
        n1, n2 = periods.joint_period(points, labels, *rules)
        found = None if n1 < 0 else (n1, n2)
    if found is not None:
        n1, n2 = found
        centres1, centres2 = first[-n1:], second[-n2:]  # one period of each, its latest
        distance = hausdorff(centres1, centres2)
        symmetric = n1 == n2 and distance <= options.symmetry_tol
        return Classification(PERIODIC, (n1, n2), symmetric, distance, amplitude)
    if len(first) < 2 or len(second) < 2:
        return Classification(IRREGULAR, None, None, math.inf, amplitude)
    return _compare_clouds(first, second, amplitude, options)


# The period search, readable: the reference the compiled one (bogie.dynamics.periods, which
# classify_sections calls) is tested against.


def _tail(count: int, period: int, options: ClassifyOptions) -> int:
    """How many of the latest ``count`` points a period must repeat over: the last half, and
    at least ``min_repeats`` periods; 0 where there are too few."""
    needed = options.min_repeats * period
    return 0 if count < max(needed, period + 1) else max(needed, count // 2)


def _returns(points: NDArray[np.float64], period: int) -> NDArray[np.float64]:
    """How far each point lies from its return after ``period`` points (max norm)."""
    return np.max(np.abs(points[period:] - points[:-period]), axis=1)


def _repeats(points: NDArray[np.float64], period: int, options: ClassifyOptions) -> bool:
    """Whether the sequence returns to itself after ``period`` points over its tail, or is
    settling onto such an orbit: its returns miss by more than the tolerance, by at most ten
    tolerances in the last third of the recording, and by a factor ``settle_ratio`` less from
    each third to the next, each third holding two periods at least (a slowly attracting cycle
    near a bifurcation; chaos and noise do not shrink so, nor does a wrong period)."""
    length = _tail(len(points), period, options)
    if not length:
        return False
    misses = _returns(points, period)
    if np.all(misses[len(misses) - (length - period) :] <= options.cluster_tol):
        return True
    if len(misses) < max(6 * period, 18):  # two periods a third at least: no chance shrinking
        return False
    thirds = [part.max() for part in np.array_split(misses, 3)]
    return thirds[-1] <= 10 * options.cluster_tol and all(
        later > 0 and earlier / later >= options.settle_ratio
        for earlier, later in itertools.pairwise(thirds)
    )


def _period(points: NDArray[np.float64], options: ClassifyOptions) -> int | None:
    """The smallest period (in crossings, at most ``max_period``) of one section's sequence."""
    for period in range(1, options.max_period + 1):
        if _repeats(points, period, options):
            return period
    return None


def _joint_period(
    first: NDArray[np.float64],
    second: NDArray[np.float64],
    order: NDArray[Any],
    options: ClassifyOptions,
) -> tuple[int, int] | None:
    """The smallest period of the interleaved sequence of crossings (``order``: section 1 or 2
    of each crossing, in time order), as (crossings of section 1, of section 2) per period."""
    points, labels = _interleaved(first, second, order)
    for period in range(1, 2 * options.max_period + 1):
        length = _tail(labels.size, period, options)
        if not length:
            break
        tail = labels[labels.size - length :]
        if np.any(tail[period:] != tail[:-period]):
            continue
        n1 = int(np.sum(tail[-period:] == 1))
        n2 = period - n1
        if max(n1, n2) > options.max_period or 0 in (n1, n2):
            continue
        if _repeats(points, period, options):
            return n1, n2
    return None


def _interleaved(
    first: NDArray[np.float64], second: NDArray[np.float64], order: NDArray[Any]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The crossings of both sections in time order, and their sections (``order``)."""
    if order.shape != (len(first) + len(second),):
        raise InputError("order must give the section of every crossing, in time order")
    labels = order.astype(np.int64)
    points = np.empty((labels.size, first.shape[1]))
    points[labels == 1] = first
    points[labels != 1] = second
    return points, labels


def _compare_clouds(
    first: NDArray[np.float64],
    second: NDArray[np.float64],
    amplitude: float,
    options: ClassifyOptions,
) -> Classification:
    """Irregular motion: a two-sample test of equal centre and spread per component. The
    clouds count as one set where each difference is within ``cloud_symmetry_tol`` plus three
    standard errors of the difference (finite samples of one chaotic set differ by that)."""
    distance = cloud_excess(first, second)
    return Classification(
        IRREGULAR, None, distance <= options.cloud_symmetry_tol, distance, amplitude
    )


@dataclass(frozen=True)
class Transition:
    """A candidate bifurcation between two consecutive parameter values of one sweep."""

    before: float
    after: float
    label: str
    kind_before: str
    kind_after: str

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


# The words of a change of classification (describe_change): of its kind, by "before->after";
# of the period; of the symmetry; of the amplitude, where it jumps by more than AMPLITUDE_JUMP
# of the larger. (The dashboard marks the changes of a streamed sweep with these words too:
# frontend/figure_style.js, generated by bogie.studies.figure_style.)
KIND_CHANGES: dict[str, str] = {
    f"{STATIONARY}->{PERIODIC}": "onset of oscillation (Hopf or jump to a cycle)",
    f"{PERIODIC}->{STATIONARY}": "oscillation dies out (cycle lost)",
    f"{PERIODIC}->{IRREGULAR}": "onset of irregular motion (chaos or quasi-periodicity)",
    f"{IRREGULAR}->{PERIODIC}": "end of irregular motion (periodic window)",
    f"{STATIONARY}->{IRREGULAR}": "onset of irregular motion from rest",
    f"{IRREGULAR}->{STATIONARY}": "irregular motion dies out",
}
PERIOD_CHANGES = {
    "doubling": "period doubling",
    "halving": "period halving",
    "other": "period change",
}
SYMMETRY_CHANGES = {"lost": "symmetry breaking", "found": "symmetry restoring"}
AMPLITUDE_CHANGE = "amplitude jump (fold or coexisting attractor)"
AMPLITUDE_JUMP = 0.25


def describe_change(
    previous: Classification, current: Classification, jump_tol: float = AMPLITUDE_JUMP
) -> str | None:
    """A short label for what changed between two classifications, or None."""
    labels = []
    if previous.kind != current.kind:
        pair = f"{previous.kind}->{current.kind}"
        labels.append(KIND_CHANGES.get(pair, f"{previous.kind} -> {current.kind}"))
    elif current.kind == PERIODIC and previous.points and current.points:
        (a1, a2), (b1, b2) = previous.points, current.points
        if (b1, b2) == (2 * a1, 2 * a2):
            labels.append(f"{PERIOD_CHANGES['doubling']} {a1} -> {b1}")
        elif (a1, a2) == (2 * b1, 2 * b2):
            labels.append(f"{PERIOD_CHANGES['halving']} {a1} -> {b1}")
        elif (a1, a2) != (b1, b2):
            labels.append(f"{PERIOD_CHANGES['other']} {a1}/{a2} -> {b1}/{b2}")
    if (
        previous.symmetric is not None
        and current.symmetric is not None
        and previous.symmetric != current.symmetric
        and STATIONARY not in (previous.kind, current.kind)
    ):
        labels.append(SYMMETRY_CHANGES["lost" if previous.symmetric else "found"])
    if previous.kind == current.kind and current.kind in (PERIODIC, IRREGULAR) and not labels:
        larger = max(previous.amplitude, current.amplitude)
        if larger > 0 and abs(current.amplitude - previous.amplitude) > jump_tol * larger:
            labels.append(AMPLITUDE_CHANGE)
    return "; ".join(labels) if labels else None


def find_transitions(
    values: ArrayLike, classifications: list[Classification], jump_tol: float = AMPLITUDE_JUMP
) -> list[Transition]:
    """Candidate bifurcations along one sweep: consecutive values whose classifications differ
    (kind, points per section, symmetry) or whose amplitude jumps by more than ``jump_tol``."""
    grid = np.asarray(values, dtype=np.float64)
    if grid.size != len(classifications):
        raise InputError("values and classifications must have the same length")
    transitions = []
    for k in range(1, grid.size):
        previous, current = classifications[k - 1], classifications[k]
        label = describe_change(previous, current, jump_tol)
        if label is not None:
            transitions.append(
                Transition(float(grid[k - 1]), float(grid[k]), label, previous.label, current.label)
            )
    return transitions
