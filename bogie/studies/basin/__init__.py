"""Basins of attraction: at one speed, a grid of initial states over two state components (the
others as given, else zero), each settled by the ensemble engine (:mod:`bogie.dynamics.ensemble`)
and coloured by the attractor it falls on (a start that lingered on a cycle that shooting finds
unstable is unresolved: :func:`bogie.dynamics.cycle_check.unless_unstable`). The rows are
computed in parallel and released in order, the attractors named in the order the rows meet
them, so the image is the same on any number of workers and after a resume.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, model_validator

from bogie.dynamics.cycle_check import Unstable, unless_unstable
from bogie.dynamics.ensemble import Attractor, EnsembleSpec, join, settle_task
from bogie.dynamics.executors import Executor, SerialExecutor, Task
from bogie.model.params import BogieParams
from bogie.model.system import STATE_INDEX
from bogie.studies.attractors import Settling, attractors_from_record, describe
from bogie.studies.options import Disturbance, Speed, StateName, form, initial_state

MAX_RESOLUTION = 200
NAME_PREFIX = "a"


class BasinOptions(Settling):
    """The basins of attraction at one speed: a grid of initial states over two state
    components, each coloured by the attractor it settles on."""

    speed: Speed = Field(
        description="forward speed [m/s]", json_schema_extra=form("speed [m/s]", 1, example=80.0)
    )
    x: StateName = Field(
        "yw1", description="the component across", json_schema_extra=form("across", 2)
    )
    x_from: float = Field(
        -0.012,
        ge=-1,
        le=1,
        description="its first value [its unit: m, rad, m/s, rad/s]",
        json_schema_extra=form("from", 2),
    )
    x_to: float = Field(
        0.012, ge=-1, le=1, description="its last value", json_schema_extra=form("to", 2)
    )
    y: StateName = Field("yt", description="the component up", json_schema_extra=form("up", 3))
    y_from: float = Field(
        -0.012, ge=-1, le=1, description="its first value", json_schema_extra=form("from", 3)
    )
    y_to: float = Field(
        0.012, ge=-1, le=1, description="its last value", json_schema_extra=form("to", 3)
    )
    resolution: int = Field(
        30,
        ge=2,
        le=MAX_RESOLUTION,
        description="cells along each axis",
        json_schema_extra=form("cells per axis", 1),
    )
    base: Disturbance = Field(
        {}, description="the other components of every start, the rest zero [m, rad, m/s, rad/s]"
    )

    @model_validator(mode="after")
    def _plane(self) -> BasinOptions:
        if self.x == self.y:
            raise ValueError(f"x and y must be two components; both are {self.x}")
        for name in (self.x, self.y):
            if name in self.base:
                raise ValueError(f"{name} is an axis of the grid: the base cannot set it")
        for axis in ("x", "y"):
            if getattr(self, f"{axis}_from") == getattr(self, f"{axis}_to"):
                raise ValueError(f"{axis}_from and {axis}_to must differ")
        return self

    def axis(self, name: str) -> list[float]:
        """The values of axis ``"x"`` or ``"y"``, from its first to its last."""
        low, high = getattr(self, f"{name}_from"), getattr(self, f"{name}_to")
        return [float(v) for v in np.linspace(low, high, self.resolution)]

    def scale(self) -> NDArray[np.float64]:
        """The size of each kept component's disturbance: an axis' span where it is one, else
        the larger span (how far apart two states at rest are told apart)."""
        spans = {
            self.x: abs(self.x_to - self.x_from) / 2,
            self.y: abs(self.y_to - self.y_from) / 2,
        }
        return np.array([spans.get(name, max(spans.values())) for name in self.keep])

    def row_starts(self, row: int) -> NDArray[np.float64]:
        """The starts of row ``row`` (its y value), across the x values."""
        starts = np.tile(np.array(initial_state(self.base)), (self.resolution, 1))
        starts[:, STATE_INDEX[self.x]] = self.axis("x")
        starts[:, STATE_INDEX[self.y]] = self.axis("y")[row]
        return starts


def basin_records(
    params: BogieParams,
    options: BasinOptions,
    executor: Executor | None = None,
    resume: Sequence[Mapping[str, Any]] = (),
) -> Iterator[dict[str, Any]]:
    """The rows of the image in order, each after the records of the attractors it meets
    first; after the stored records ``resume`` of the same request, the rows not stored."""
    pool = executor or SerialExecutor()
    spec = options.ensemble(params, options.speed, options.scale())
    known = [r for r in resume if r["type"] == "basin_attractor"]
    groups = [attractor for _, attractor in attractors_from_record({"attractors": known}, options)]
    names = [r["name"] for r in known]
    done = {r["row"] for r in resume if r["type"] == "basin_row"}
    rows = [j for j in range(options.resolution) if j not in done]
    tasks = [Task(settle_task, (spec, options.row_starts(j))) for j in rows]
    settled: dict[int, list[Any]] = {}
    unstable = Unstable()
    released = 0
    for index, one in pool.stream(tasks):
        settled.setdefault(index, []).append(one)
        while len(settled.get(released, [])) == options.resolution:
            row = settled.pop(released)
            yield from _row(options, spec, rows[released], row, groups, names, unstable)
            released += 1


def _row(
    options: BasinOptions,
    spec: EnsembleSpec,
    row: int,
    settled: Sequence[Any],
    groups: list[Attractor],
    names: list[str],
    unstable: Unstable,
) -> Iterator[dict[str, Any]]:
    cells: list[str | None] = []
    for column, one in enumerate(settled):
        before, index = len(groups), row * options.resolution + column
        # (a start that lingered on an unstable cycle is unresolved, not an attractor's)
        one = unless_unstable(spec, one, index, groups, unstable)
        found = join(groups, one, index, spec.scale, spec.tolerance)
        if len(groups) > before:
            names.append(f"{NAME_PREFIX}{len(names) + 1}")
            yield _attractor(options, names[-1], groups[-1], one)
        cells.append(None if found is None else names[groups.index(found)])
    yield {
        "type": "basin_row",
        "row": row,
        "y": options.axis("y")[row],
        "cells": cells,
        "simulated_seconds": float(sum(one.time for one in settled)),
    }


def _attractor(
    options: BasinOptions, name: str, attractor: Attractor, first: Any
) -> dict[str, Any]:
    return {"type": "basin_attractor", **describe(options, name, attractor, first.classification)}


def basin_counts(rows: Sequence[Mapping[str, Any]]) -> dict[str | None, int]:
    """How many cells each attractor's basin holds (None: unresolved)."""
    counts: dict[str | None, int] = {}
    for row in rows:
        for cell in row["cells"]:
            counts[cell] = counts.get(cell, 0) + 1
    return counts
