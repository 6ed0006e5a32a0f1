"""Calibration targets from the motion itself, not from the continuation: what a paper reports
of the motion above the critical speeds (the attractor a path reaches, the end of a
hysteresis, Lyapunov exponents), computed as the sweep and the Lyapunov study compute them.

- ``attractor`` at ``speed``: the motion the path from ``protocol.start`` reaches there (up
  when it starts below, down when above, from the disturbance when it starts there), classed
  as one of :data:`CLASSES`, periodic motion with its number of Sigma1 points ("symmetric
  periodic 3"). Its residual is the weight times the share of the asked aspects (kind,
  symmetry, period) that differ: a step, for a global search, not for least squares.
- ``hysteresis_end`` from ``speed``: a down path started there (above D, on the asymmetric
  motion) in steps of ``protocol.dv``; the first speed where the motion is symmetric again
  (stationary, or symmetric periodic or irregular) is located by bisection between it and the
  last asymmetric one, to ``protocol.width``, each midpoint warm-started from the asymmetric
  side as the path comes. The speed where the path turns symmetric [m/s]; the start itself
  where its motion is symmetric there.
- ``irregular_end`` from ``speed``: as ``hysteresis_end``, the first speed where the down path
  is regular again (stationary or periodic, of any symmetry): where a chaotic attractor
  entered above ends (the paper's hysteresis: asymmetric chaos down to 124.373 m/s). The
  start itself where its motion is regular there.
- ``lyapunov`` at ``speed``: exponent number ``protocol.exponent`` (1: the largest) [1/s],
  the mean over the initial states ``protocol.starts`` (two at least), each integrated for a
  ``transient`` then averaged over ``duration`` s. The spread of the states' values is the
  target's tolerance: the residual is ``weight * (mean - value) / max(spread, LYAPUNOV_FLOOR)``.

Every speed lies in the calibration's range [v_min, v_max].
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from bogie.dynamics.classify import IRREGULAR, PERIODIC, STATIONARY, Classification
from bogie.dynamics.sweep import SweepRecord, SweepSpec, carried_state, follow
from bogie.errors import InputError
from bogie.model.layout import STATE_NAMES, state
from bogie.model.params import BogieParams
from bogie.studies.options import build_options

ATTRACTOR, HYSTERESIS_END, LYAPUNOV = "attractor", "hysteresis_end", "lyapunov"
IRREGULAR_END = "irregular_end"
MOTION_QUANTITIES = (ATTRACTOR, HYSTERESIS_END, IRREGULAR_END, LYAPUNOV)
CLASSES = (
    "stationary",
    "symmetric periodic",
    "asymmetric periodic",
    "symmetric irregular",
    "asymmetric irregular",
)
DISTURBANCE = {"yw1": 0.012}  # [m]: the paper's start, a wheelset 12 mm off the centre
# The least tolerance of a Lyapunov target [1/s]: two states on one periodic orbit agree to
# far less than the error of a 300 s average (about 1/duration).
LYAPUNOV_FLOOR = 0.01
# The protocol's keys each motion quantity takes (the others are refused, naming them).
PROTOCOL_KEYS = {
    ATTRACTOR: ("start", "dv", "transient", "record", "disturbance"),
    HYSTERESIS_END: ("dv", "width", "transient", "record", "disturbance"),
    IRREGULAR_END: ("dv", "width", "transient", "record", "disturbance"),
    LYAPUNOV: ("exponent", "starts", "transient", "duration", "interval"),
}


@dataclass(frozen=True)
class Protocol:
    """How a motion target is computed (see the module docstring): the path's start [m/s],
    its step [m/s], the bisection's width [m/s], the seconds discarded and recorded per
    speed, the disturbance [m, rad, m/s, rad/s] it starts from (named state components, the
    rest zero); for ``lyapunov`` the exponent's number, the initial states, the seconds
    averaged and the re-orthonormalisation interval [s]."""

    start: float | None = None
    dv: float = 0.1
    width: float = 0.005
    transient: float = 30.0
    record: float = 30.0
    disturbance: Mapping[str, float] = field(default_factory=lambda: dict(DISTURBANCE))
    exponent: int = 1
    starts: tuple[Mapping[str, float], ...] = ()
    duration: float = 300.0
    interval: float = 0.5


def protocol(quantity: str, given: Mapping[str, Any] | None) -> Protocol:
    """The protocol of a ``quantity`` target from its request's mapping; InputError naming
    what is wrong."""
    given = dict(given or {})
    allowed = PROTOCOL_KEYS[quantity]
    extra = sorted(set(given) - set(allowed))
    if extra:
        raise InputError(
            f"the protocol of a {quantity} target takes {', '.join(allowed)}; got "
            f"{', '.join(extra)}"
        )
    for name in ("start", "dv", "width", "transient", "record", "duration", "interval"):
        value = given.get(name)
        zero = name == "transient"  # (no transient: recorded from the start)
        if value is not None and not (is_number(value) and (value > 0 or (zero and value == 0))):
            least = ">= 0" if zero else "> 0"
            raise InputError(
                f"{quantity} protocol: {name} must be a finite number {least}; got {value!r}"
            )
    if quantity == ATTRACTOR and given.get("start") is None:
        raise InputError(
            "an attractor target needs protocol.start: the speed its path starts "
            "at [m/s] (below the target's speed: up; above: down)"
        )
    exponent = given.get("exponent", 1)
    if (
        isinstance(exponent, bool)
        or not isinstance(exponent, int)
        or not 1 <= exponent <= len(STATE_NAMES)
    ):
        raise InputError(
            f"lyapunov protocol: exponent must be an integer in [1, "
            f"{len(STATE_NAMES)}]; got {exponent!r}"
        )
    starts = tuple(_disturbance(quantity, s) for s in given.get("starts", ()))
    if quantity == LYAPUNOV and len(starts) < 2:
        raise InputError(
            "a lyapunov target needs at least two initial states in protocol.starts (their "
            f"spread is its tolerance); got {len(starts)}"
        )
    made = Protocol(
        **{k: v for k, v in given.items() if k not in ("starts", "disturbance")}, starts=starts
    )
    if "disturbance" in given:
        made = replace(made, disturbance=_disturbance(quantity, given["disturbance"]))
    if made.width >= made.dv:
        raise InputError(
            f"{quantity} protocol: width ({made.width}) must be less than dv ({made.dv})"
        )
    return made


def is_number(value: Any) -> bool:
    """A finite int or float (not a bool, not a string)."""
    return not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)


def _disturbance(quantity: str, value: Any) -> dict[str, float]:
    if not isinstance(value, Mapping) or not value:
        raise InputError(
            f"{quantity} protocol: an initial state is an object of named state "
            f"components, e.g. {DISTURBANCE}; got {value!r}"
        )
    try:
        state(**{str(k): float(v) for k, v in value.items()})
    except (TypeError, ValueError):
        raise InputError(
            f"{quantity} protocol: initial state values are numbers; got {value!r}"
        ) from None
    if not all(is_number(v) for v in value.values()):
        raise InputError(f"{quantity} protocol: initial state values must be finite; got {value!r}")
    return {str(k): float(v) for k, v in value.items()}


@dataclass(frozen=True)
class AttractorClass:
    """An attractor's class as a target names it: ``kind`` (stationary, periodic,
    irregular), ``symmetric`` (None for stationary motion), ``period`` (Sigma1 points of
    periodic motion; None: any)."""

    kind: str
    symmetric: bool | None
    period: int | None = None

    @classmethod
    def parse(cls, text: Any) -> AttractorClass:
        words = str(text).split()
        period = None
        if len(words) == 3 and words[2].isdigit() and int(words[2]) >= 1:
            period = int(words.pop())
        name = " ".join(words)
        if not isinstance(text, str) or name not in CLASSES or (period and "periodic" not in name):
            raise InputError(
                f"unknown attractor class {text!r}; known: {', '.join(CLASSES)} "
                "(periodic ones may add their number of Sigma1 points: "
                "'symmetric periodic 3')"
            )
        if name == STATIONARY:
            return cls(STATIONARY, None)
        symmetry, kind = words
        return cls(kind, symmetry == "symmetric", period)

    @classmethod
    def of(cls, classification: Classification) -> AttractorClass:
        """The class of the motion a sweep classified (growing motion counts as irregular)."""
        if classification.kind == STATIONARY:
            return cls(STATIONARY, None)
        kind = PERIODIC if classification.kind == PERIODIC else IRREGULAR
        points = classification.points
        period = points[0] if kind == PERIODIC and points is not None else None
        return cls(kind, bool(classification.symmetric), period)

    @property
    def name(self) -> str:
        if self.kind == STATIONARY:
            return STATIONARY
        text = f"{'symmetric' if self.symmetric else 'asymmetric'} {self.kind}"
        return f"{text} {self.period}" if self.period else text

    def mismatch(self, found: AttractorClass) -> float:
        """The share of this class's aspects (kind, symmetry, period) that ``found`` lacks."""
        aspects = [self.kind == found.kind]
        if self.kind != STATIONARY:
            aspects.append(self.symmetric == found.symmetric)
        if self.period is not None:
            aspects.append(self.period == found.period)
        return 1.0 - sum(aspects) / len(aspects)


def is_symmetric(classification: Classification) -> bool:
    return classification.kind == STATIONARY or classification.symmetric is True


def is_regular(classification: Classification) -> bool:
    return classification.kind in (STATIONARY, PERIODIC)


# What ends each down-path quantity, and its words for a path that never gets there.
PATH_ENDS: dict[str, tuple[Callable[[Classification], bool], str]] = {
    HYSTERESIS_END: (is_symmetric, "asymmetric"),
    IRREGULAR_END: (is_regular, "irregular"),
}


def _spec(params: BogieParams, protocol: Protocol, path: Sequence[float]) -> SweepSpec:
    """The sweep along ``path`` with the protocol's times and disturbance, a sweep's defaults
    for the rest (kept components, integrator, classification)."""
    from bogie.studies.sweep import SweepOptions, bogie_sweep_spec

    # (over the path's range and step; its speeds are the path's own, the targets' among them)
    step = protocol.dv if path[-1] >= path[0] else -protocol.dv
    options = build_options(
        SweepOptions,
        v_start=path[0],
        v_end=path[-1],
        dv=step,
        transient=protocol.transient,
        record=protocol.record,
    )
    return bogie_sweep_spec(params, options, state(**protocol.disturbance))


def speed_path(start: float, ends: Sequence[float], dv: float) -> list[float]:
    """The speeds from ``start`` in steps of ``dv`` toward the farthest of ``ends`` (all on
    one side), each of ``ends`` among them."""
    far = max(ends, key=lambda v: abs(v - start))
    steps = math.floor(abs(far - start) / dv + 1e-9)
    sign = 1.0 if far >= start else -1.0
    grid = [start + sign * dv * k for k in range(steps + 1)]
    # (an end one step away by rounding replaces its grid speed)
    speeds = {v for v in grid if min(abs(v - e) for e in ends) > 1e-9 * max(1.0, abs(v))}
    return sorted(speeds | set(ends), reverse=sign < 0)


def attractor_classes(
    params: BogieParams, speeds: Sequence[float], protocol: Protocol
) -> dict[float, str]:
    """The class of the motion at each of ``speeds`` (all on one side of ``protocol.start``)
    on the path from its start."""
    assert protocol.start is not None
    path = speed_path(protocol.start, speeds, protocol.dv)
    direction = "up" if path[-1] >= path[0] else "down"
    spec = _spec(params, protocol, path)
    found = {}
    for record in follow(spec, path, direction):
        if record.value in speeds:
            found[record.value] = AttractorClass.of(record.classification).name
    return found


def path_end(
    params: BogieParams, quantity: str, start: float, protocol: Protocol, v_min: float
) -> tuple[float, float]:
    """Where the down path from ``start`` first has the motion that ends ``quantity`` (one of
    :data:`PATH_ENDS`: symmetric, or regular) [m/s], and its precision [m/s] (0: so at the
    start); LookupError if it never has it down to ``v_min``."""
    ended, before = PATH_ENDS[quantity]
    path = speed_path(start, [v_min], protocol.dv)
    spec = _spec(params, protocol, path)
    last: SweepRecord | None = None
    for record in follow(spec, path, "down"):
        if ended(record.classification):
            if last is None:
                return start, 0.0
            return _bisect(spec, last, record, protocol.width, ended)
        last = record
    raise LookupError(f"the down path from {start:g} m/s stays {before} down to {path[-1]:g} m/s")


def _bisect(
    spec: SweepSpec,
    before: SweepRecord,
    after: SweepRecord,
    width: float,
    ended: Callable[[Classification], bool],
) -> tuple[float, float]:
    low, high = before, after  # (low: the path's side; speeds fall from it)
    while abs(low.value - high.value) > width:
        middle = 0.5 * (low.value + high.value)
        (record,) = follow(spec, [middle], "down", start=carried_state(low))
        if ended(record.classification):
            high = record
        else:
            low = record
    return 0.5 * (low.value + high.value), 0.5 * abs(low.value - high.value)


def lyapunov_exponents(
    params: BogieParams, speed: float, protocol: Protocol, count: int
) -> list[list[float]]:
    """The ``count`` largest exponents [1/s] at ``speed`` from each of ``protocol.starts``."""
    from bogie.dynamics.lyapunov import lyapunov_spectrum
    from bogie.model.system import BOGIE

    found = []
    for start in protocol.starts:
        result = lyapunov_spectrum(
            BOGIE,
            params.to_vector(speed),
            state(**start),
            count=count,
            duration=protocol.duration,
            interval=protocol.interval,
            transient=protocol.transient,
        )
        found.append([float(v) for v in result.exponents])
    return found


def group(items: Sequence[Any], key: Any) -> Iterator[tuple[Any, list[Any]]]:
    """Items with equal ``key(item)`` together, in the order their keys first come."""
    groups: dict[Any, list[Any]] = {}
    for item in items:
        groups.setdefault(key(item), []).append(item)
    yield from groups.items()


def path_key(speed: float, protocol: Protocol) -> tuple[Any, ...]:
    """Attractor targets sharing a path: same start, side, step, times and disturbance."""
    assert protocol.start is not None
    return (
        protocol.start,
        side_name(speed, protocol.start),
        protocol.dv,
        protocol.transient,
        protocol.record,
        tuple(sorted(protocol.disturbance.items())),
    )


def spectrum_key(speed: float, protocol: Protocol) -> tuple[Any, ...]:
    """Lyapunov targets sharing their trajectories: same speed, states and times."""
    return (
        speed,
        protocol.transient,
        protocol.duration,
        protocol.interval,
        tuple(tuple(sorted(s.items())) for s in protocol.starts),
    )


def side_name(speed: float, start: float) -> str:
    return "up" if speed > start else "down" if speed < start else "cold"


def mean_and_spread(values: Sequence[float]) -> tuple[float, float]:
    array = np.asarray(values, dtype=np.float64)
    return float(array.mean()), float(array.max() - array.min())
