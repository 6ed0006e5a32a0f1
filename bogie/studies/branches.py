"""The tree of the bogie's periodic branches as data: the labels of its special points, derived
here and nowhere else; one JSON record per event (the same from the CLI, the service and
Python); the ``bogie.continuation`` document; the table of special points.

Labels (the paper's letters where it has them): ``C`` the nonlinear critical speed, the first
fold of the branch from the Hopf point where the speed has a minimum and the cycles change
stability; ``F`` any other fold; ``D`` a symmetry-breaking point where the stable symmetric
cycles end (``BP`` one among unstable cycles, or a branch point of the full-period problem);
``PD`` a period doubling; ``NS`` a Neimark-Sacker point; ``G`` a grazing of a flange. ``A``, the
Hopf point, is the first record of a continuation job, not an orbit.

Its records and its document: :mod:`bogie.studies.stationary.format`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any

import numpy as np

from bogie.dynamics.branching import BranchEnd, BranchStart, follow_tree
from bogie.dynamics.events import (
    BRANCH_POINT,
    FOLD,
    GRAZING,
    NEIMARK_SACKER,
    PERIOD_DOUBLING,
    SYMMETRY_BREAKING,
)
from bogie.dynamics.integration import Crossings, Section, integrate
from bogie.dynamics.orbits import OrbitPoint, OrbitSettings
from bogie.dynamics.periodic import Start
from bogie.errors import InputError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE, STATE_INDEX
from bogie.studies.simulate import SECTIONS

Record = dict[str, Any]
FORMAT = "bogie.continuation"
FORMAT_VERSION = 2

_LETTERS = {
    FOLD: "F",
    SYMMETRY_BREAKING: "BP",
    PERIOD_DOUBLING: "PD",
    NEIMARK_SACKER: "NS",
    BRANCH_POINT: "BP",
    GRAZING: "G",
}
# Extrema of yw1: where dyw1 = 0.
_YW1_EXTREMA = Section.zero_of(BOGIE.dimension, STATE_INDEX["dyw1"])


def is_critical_fold(point: OrbitPoint) -> bool:
    """Whether the point is a candidate for C: a fold of the first branch (the one from the
    Hopf point) at a minimum of the speed, with stable cycles on one side."""
    special = point.special
    return (
        special is not None
        and special.kind == FOLD
        and special.turn == "minimum"
        and special.stable_before != special.stable_after
        and point.branch == 0
    )


def special_label(point: OrbitPoint, earlier: Sequence[OrbitPoint] = ()) -> str | None:
    """The label of a special point (None for a plain one), given the special points before it
    in the stream (``C`` goes to the first critical fold only)."""
    special = point.special
    if special is None:
        return None
    if special.kind == FOLD and is_critical_fold(point):
        return "F" if any(is_critical_fold(e) for e in earlier) else "C"
    if special.kind == SYMMETRY_BREAKING and special.stable_before != special.stable_after:
        return "D"
    return _LETTERS[special.kind]


def special_labels(points: Iterable[OrbitPoint]) -> list[tuple[OrbitPoint, str]]:
    """The special points among ``points`` with their labels, in order."""
    found: list[OrbitPoint] = []
    labelled = []
    for point in points:
        label = special_label(point, found)
        if label is not None:
            labelled.append((point, label))
            found.append(point)
    return labelled


def max_abs_yw1(params: BogieParams, point: OrbitPoint) -> float:
    """The largest |yw1| over the orbit [m], exact: at the orbit's zeros of dyw1, located on
    the dense output."""
    result = integrate(
        BOGIE,
        params.to_vector(point.value),
        point.state,
        point.period,
        section=_YW1_EXTREMA,
        rtol=1e-10,
        atol=1e-13,
    )
    extrema = np.abs(result.crossings.y[:, STATE_INDEX["yw1"]])
    return float(max(extrema.max(initial=0.0), abs(point.state[STATE_INDEX["yw1"]])))


def _on_section(crossings: Crossings, section: int, name: str) -> list[float]:
    """One component's values at an orbit's crossings of one section [m]."""
    return crossings.on(section).y[:, STATE_INDEX[name]].tolist() if len(crossings) else []


def orbit_record(params: BogieParams, point: OrbitPoint, label: str | None) -> Record:
    """The JSON record of one point of a branch (module docstring)."""
    data = point.as_dict()
    orbit, crossings = point.orbit, point.crossings
    # (all 14 components: views 1, 3 and 5 of docs/figures.md need these)
    del data["orbit"], data["crossings"]
    if data["special"] is not None:
        data["special"]["label"] = label
    return {
        "type": "orbit",
        **data,
        "max_abs_yw1": max_abs_yw1(params, point),
        **{
            f"sigma{k}_{name}": _on_section(crossings, k, name)
            for k in (1, 2)
            for name in ("yt", "yw1")
        },
        "orbit_yw1": orbit[:, STATE_INDEX["yw1"]].tolist(),
        "orbit_dyw1": orbit[:, STATE_INDEX["dyw1"]].tolist(),
    }


def tree_records(
    params: BogieParams,
    start: Start,
    settings: OrbitSettings,
    *,
    switch: str,
    stop: Callable[[], bool] | None = None,
) -> Iterator[Record]:
    """The records of the tree of branches from ``start``, new ones started where ``switch``
    (the continuation options' field) says (see :func:`bogie.dynamics.branching.follow_tree`),
    special points labelled. Asked to switch at
    D only or PD only, a tree with no such point raises :class:`InputError` after its records:
    the branches asked for cannot be started."""
    specials: list[OrbitPoint] = []
    points = 0
    for item in follow_tree(start, settings, switch=switch, section=SECTIONS, stop=stop):
        if isinstance(item, BranchStart):
            yield {"type": "branch", **item.as_dict()}
        elif isinstance(item, BranchEnd):
            yield {"type": "branch_end", **item.as_dict()}
        else:
            label = special_label(item, specials)
            if label is not None:
                specials.append(item)
            points += 1
            yield orbit_record(params, item, label)
    wanted = {
        "D": (SYMMETRY_BREAKING, "symmetry-breaking point D"),
        "PD": (PERIOD_DOUBLING, "period doubling"),
    }.get(switch)
    if wanted and not any(p.special is not None and p.special.kind == wanted[0] for p in specials):
        raise InputError(
            f"switch {switch}: no {wanted[1]} on the {points} points computed in "
            f"[{settings.mu_min:g}, {settings.mu_max:g}] m/s, so no branch to start there "
            "(widen the speed range or the number of points, or switch at all or none)"
        )


def continuation_document(
    settings: dict[str, Any], records: Sequence[Record], params: BogieParams | None = None
) -> dict[str, Any]:
    """The ``bogie.continuation`` document (version 2) of a continuation's records: the Hopf
    point, the root locus, the periodic points of every branch, the branches and the table
    of special points."""
    orbits = [r for r in records if r.get("type") == "orbit"]
    ends = {r["branch"]: r for r in records if r.get("type") == "branch_end"}
    branches = [
        {
            **{k: v for k, v in r.items() if k != "type"},
            "end": {k: v for k, v in ends[r["branch"]].items() if k not in ("type", "branch")}
            if r["branch"] in ends
            else None,
        }
        for r in records
        if r.get("type") == "branch"
    ]
    return {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "settings": settings,
        "params": None if params is None else params.model_dump(),
        "hopf": next((r for r in records if r.get("type") == "hopf"), None),
        "branch_stationary": [r for r in records if r.get("type") == "stationary"],
        "branch_periodic": orbits,
        "branches": branches,
        "special_points": special_points_table(orbits),
    }


# What the table of special points reads of an orbit record (see light_orbit).
_TABLE_KEYS = ("type", "branch", "value", "period", "max_abs_yw1", "multipliers", "special")


def light_orbit(record: Record) -> Record:
    """A record as the rest of a continuation document reads it: an orbit cut to what its
    table of special points needs (its samples and strikes are written one by one)."""
    return {k: record[k] for k in _TABLE_KEYS} if record.get("type") == "orbit" else record


def strike_name(special: Record) -> str | None:
    """Which strike grazes, in words (None for the other kinds, and in documents written before
    strikes were named)."""
    if special.get("strike") is None:
        return None
    side = {1: "+", -1: "-"}.get(special.get("side") or 0, "?")
    name = special.get("switching_name") or f"switching function {special['switching_function']}"
    return f"{name}, strike {special['strike']}, side {side}"


def special_points_table(orbits: Iterable[Record]) -> list[Record]:
    """One row per special point of the orbit records: label, kind, branch, speed and its
    precision, period, max |yw1|, the multiplier of largest modulus, how it was located and,
    for a grazing, which strike of which flange."""
    rows = []
    for r in orbits:
        special = r.get("special")
        if special is None:
            continue
        leading = max((complex(*m) for m in r["multipliers"]), key=abs)
        rows.append(
            {
                "label": special["label"],
                "kind": special["kind"],
                "branch": r["branch"],
                "speed": r["value"],
                "precision": special["precision"],
                "period": r["period"],
                "max_abs_yw1": r["max_abs_yw1"],
                "stable_before": special["stable_before"],
                "stable_after": special["stable_after"],
                "refined": special["refined"],
                "leading_multiplier": [leading.real, leading.imag],
                "located_by": special["located_by"],
                "strike": strike_name(special),
            }
        )
    return rows
