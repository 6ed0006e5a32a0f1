"""Attractor maps: which motions the bogie can settle on at each speed, and how often a random
disturbance sends it to each.

At each speed of the range, ``starts`` initial states drawn uniformly from a box of disturbances
(half-widths per state component, the rest zero; a recorded seed, so the same request draws the
same starts) and the end states of the previous speed's attractors are each integrated until
the motion is told (:mod:`bogie.dynamics.ensemble`: at rest, a cycle seen twice, settled
irregular motion, or unresolved when the budget ends). A cycle that few starts found is checked
by shooting (:mod:`bogie.dynamics.cycle_check`): starts that lingered on an unstable cycle are
unresolved, not an attractor. The settled starts are grouped into
attractors (rest, a symmetric cycle, an asymmetric pair, irregular motion), named, and the names
carried from speed to speed. Each attractor's basin fraction counts the random starts only (the
seeds from the previous speed find attractors whose basins are small, and count zero).

Per speed: the attractors with their fractions and standard errors, the starts left unresolved
(never counted as irregular), and the smallest disturbance that ends in hunting (any motion but
rest), as a fraction of the box.
"""

from __future__ import annotations

import itertools
import math
import re
from collections import Counter
from collections.abc import Iterator, Mapping, Sequence
from typing import Annotated, Any

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, ValidationInfo, field_validator

from bogie.dynamics.classify import STATIONARY, Classification
from bogie.dynamics.cycle_check import confirmed
from bogie.dynamics.ensemble import (
    UNRESOLVED,
    WINDOW,
    Attractor,
    EnsembleSpec,
    Settled,
    match_attractors,
    settle_all,
)
from bogie.dynamics.executors import Executor, SerialExecutor
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE, STATE_INDEX
from bogie.studies.options import (
    Components,
    Flags,
    Integration,
    StateName,
    Tolerance,
    form,
    parse_state,
)
from bogie.studies.simulate import SECTIONS
from bogie.studies.sweep import DEFAULT_KEEP, SpeedRange

MAX_STARTS = 10_000
NAME_PREFIX = "a"  # attractors are named a1, a2, ... in the order first found

Box = Annotated[
    dict[StateName, Annotated[float, Field(gt=0.0, le=1.0)]],
    Flags(parse=parse_state, metavar="NAME=HALF_WIDTH,..."),
]


class Settling(Integration):
    """How each start is integrated until its motion is told (the options the studies that
    settle many starts share)."""

    segment: float = Field(
        1.0,
        gt=0,
        le=100,
        description="seconds integrated between two looks at a start's motion [s]",
    )
    budget: float = Field(
        30.0,
        gt=0,
        le=1e4,
        description="the most seconds a start is integrated before it is reported unresolved [s]",
        json_schema_extra=form("budget per start [s]", 2),
    )
    keep: Components = Field(
        list(DEFAULT_KEEP),
        min_length=1,
        max_length=14,
        description="state components the attractors are told apart by, at each crossing",
    )
    rtol: Tolerance = Field(1e-6, description="relative tolerance")
    atol: Tolerance = Field(1e-10, description="absolute tolerance")

    @field_validator("budget")
    @classmethod
    def _one_segment_at_least(cls, budget: float, info: ValidationInfo) -> float:
        segment = info.data.get("segment")
        if segment is not None and budget < WINDOW * segment:
            raise ValueError(
                f"budget must be at least {WINDOW} segments ({WINDOW * segment:g} s): the "
                "motion is first looked at over that many"
            )
        return budget

    def ensemble(
        self, params: BogieParams, speed: float, scale: NDArray[np.float64]
    ) -> EnsembleSpec:
        """How each start is settled at ``speed``, states at rest told apart on ``scale`` (per
        kept component: the study's ``scale()``)."""
        return EnsembleSpec(
            system=BOGIE,
            parameters=params.to_vector(speed),
            section=SECTIONS,
            keep=tuple(STATE_INDEX[name] for name in self.keep),
            scale=scale,
            segment=self.segment,
            budget=self.budget,
            integrator=self.integrator(),
        )


class AttractorOptions(Settling, SpeedRange):
    """Map the attractors over a speed range: at each speed, settle random starts from a box
    of disturbances (and the previous speed's attractors), group them into attractors, and
    give each its basin fraction."""

    starts: int = Field(
        100,
        ge=1,
        le=MAX_STARTS,
        description="random initial states per speed",
        json_schema_extra=form("random starts per speed", 2),
    )
    seed: int = Field(
        0,
        ge=0,
        le=2**32 - 1,
        description="seed of the random starts (the same seed, the same starts)",
    )
    box: Box = Field(
        {"yw1": 0.012, "yw2": 0.012, "yt": 0.012},
        min_length=1,
        description="half-width of the disturbance box per state component [m, rad, m/s, "
        "rad/s], the rest zero: each start is uniform in it",
        json_schema_extra=form("disturbance box (half-widths)", 3),
    )

    def scale(self) -> NDArray[np.float64]:
        """The size of each kept component's disturbance (its half-width in the box, else the
        box's largest): how far apart two states at rest are told apart."""
        return np.array([self.box.get(name, max(self.box.values())) for name in self.keep])

    def random_starts(self, index: int) -> NDArray[np.float64]:
        """The random starts of the ``index``-th speed (its own stream of the seed: the same on
        any number of workers and after a resume)."""
        rng = np.random.default_rng([self.seed, index])
        starts = np.zeros((self.starts, BOGIE.dimension))
        for name, half in self.box.items():
            starts[:, STATE_INDEX[name]] = rng.uniform(-half, half, self.starts)
        return starts

    def size(self, start: NDArray[np.float64]) -> float:
        """A start's disturbance as a fraction of the box (the largest over its components)."""
        return max(abs(float(start[STATE_INDEX[n]])) / half for n, half in self.box.items())


def speed_record(
    options: AttractorOptions,
    spec: EnsembleSpec,
    speed: float,
    settled: Sequence[Settled],
    attractors: Sequence[Attractor],
    starts: NDArray[np.float64],
    previous: Sequence[tuple[str, Attractor]],
    names: Iterator[str],
) -> tuple[dict[str, Any], list[tuple[str, Attractor]]]:
    """The record of one speed from its settled starts (the random ones first, then the
    seeds) and their ``attractors`` (:func:`group_attractors`' of them), and its named
    attractors for the next speed."""
    count = options.starts
    found = match_attractors(previous, attractors, spec.scale, names)
    named = list(zip(found, attractors, strict=True))
    unresolved = [s for s in settled[:count] if s.kind == UNRESOLVED]
    reasons = Counter(one.reason for one in unresolved)
    hunting = [
        i
        for _, attractor in named
        if attractor.kind != STATIONARY
        for member in attractor.members
        for i in member
        if i < count
    ]
    smallest = min(hunting, key=lambda i: options.size(starts[i]), default=None)
    record = {
        "type": "speed_attractors",
        "speed": speed,
        "starts": count,
        "attractors": [_entry(options, name, a, count, settled) for name, a in named],
        "unresolved": len(unresolved),
        "unresolved_reasons": dict(reasons),
        "smallest_hunting": None
        if smallest is None
        else {
            "size": options.size(starts[smallest]),
            "start": {n: float(starts[smallest][STATE_INDEX[n]]) for n in options.box},
        },
        "simulated_seconds": float(sum(s.time for s in settled)),
    }
    return record, named


def _entry(
    options: AttractorOptions,
    name: str,
    attractor: Attractor,
    count: int,
    settled: Sequence[Settled],
) -> dict[str, Any]:
    members = [sum(1 for i in member if i < count) for member in attractor.members]
    fraction = sum(members) / count
    first = settled[attractor.members[0][0]]
    return {
        **describe(options, name, attractor, first.classification),
        "fraction": fraction,
        "standard_error": math.sqrt(fraction * (1 - fraction) / count),
        "members": members,
        "found_from_previous": any(i >= count for m in attractor.members for i in m),
    }


def describe(
    options: Settling, name: str, attractor: Attractor, classification: Classification | None
) -> dict[str, Any]:
    """What an attractor is (the entries an attractor map and a basin image both write):
    its name, kind and label, a cycle's points, its symmetry, its amplitude, its fingerprint
    and a state on each member."""
    return {
        "name": name,
        "kind": attractor.kind,
        "label": attractor_label(classification, attractor),
        "points": None if attractor.points is None else list(attractor.points),
        "symmetric": attractor.symmetric,
        "amplitude": dict(zip(options.keep, attractor.amplitude.tolist(), strict=True)),
        "section1": attractor.fingerprints[0][0].tolist(),
        "section2": attractor.fingerprints[0][1].tolist(),
        "states": [state.tolist() for state in attractor.states],
    }


def attractor_label(classification: Classification | None, attractor: Attractor) -> str:
    if attractor.kind == STATIONARY:
        return STATIONARY if attractor.symmetric else "stationary, asymmetric pair"
    kind = classification.label.split(",")[0] if classification is not None else attractor.kind
    return f"{kind}, symmetric" if attractor.symmetric else f"{kind}, asymmetric pair"


def attractors_from_record(
    record: Mapping[str, Any], options: Settling
) -> list[tuple[str, Attractor]]:
    """The named attractors of a stored record (to seed and name the next speed's on a
    resume)."""
    found = []
    for entry in record["attractors"]:
        width = len(options.keep)
        fingerprint = (
            np.array(entry["section1"], dtype=np.float64).reshape(-1, width),
            np.array(entry["section2"], dtype=np.float64).reshape(-1, width),
        )
        states = [np.array(s) for s in entry["states"]]
        members: list[list[int]] = [[] for _ in states]
        points = None if entry["points"] is None else tuple(entry["points"])
        fingerprints = [fingerprint, (fingerprint[1], fingerprint[0])][: len(states)]
        found.append(
            (
                entry["name"],
                Attractor(entry["kind"], points, entry["symmetric"], fingerprints, members, states),
            )
        )
    return found


def next_names(records: Sequence[Mapping[str, Any]]) -> Iterator[str]:
    """The names not given yet, in order (after those in ``records``)."""
    numbers = [
        int(match.group(1))
        for record in records
        for entry in record["attractors"]
        if (match := re.fullmatch(rf"{NAME_PREFIX}(\d+)", entry["name"]))
    ]
    return (f"{NAME_PREFIX}{k}" for k in itertools.count(max(numbers, default=0) + 1))


def seeds(previous: Sequence[tuple[str, Attractor]]) -> NDArray[np.float64]:
    """The end states of the previous speed's attractors, every member's."""
    states = [state for _, attractor in previous for state in attractor.states]
    return np.array(states).reshape(len(states), BOGIE.dimension)


def attractor_map(
    params: BogieParams,
    options: AttractorOptions,
    executor: Executor | None = None,
    resume: Sequence[Mapping[str, Any]] = (),
) -> Iterator[dict[str, Any]]:
    """The record of each speed, one after the other (each seeds the next with its attractors),
    the starts of a speed in parallel on ``executor`` (None: in this process). After the
    stored records ``resume`` of the same request, it goes on from the next speed, seeded and
    named from the last one."""
    pool = executor or SerialExecutor()
    speeds = options.grid()
    stored = [r for r in resume if r["type"] == "speed_attractors"]
    previous = attractors_from_record(stored[-1], options) if stored else []
    names = next_names(stored)
    for index in range(len(stored), len(speeds)):
        spec = options.ensemble(params, speeds[index], options.scale())
        starts = options.random_starts(index)
        settled = settle_all(pool, spec, starts, seeds(previous))
        settled, attractors = confirmed(pool, spec, settled, options.starts)
        record, previous = speed_record(
            options, spec, speeds[index], settled, attractors, starts, previous, names
        )
        yield record
