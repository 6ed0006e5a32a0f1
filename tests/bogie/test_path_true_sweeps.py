"""Parallel sweeps follow the sequential path: the records on 1, 2 and 4 workers agree at every
speed (labels; section points of periodic motion to 1e-6 of the amplitude), except at the
speeds where the sequential path itself is decided by rounding, which these tests find by
sweeping again from disturbances 1e-12 apart (on gao2012-v1 going up: 136-138 m/s, where a chaotic
transient settles onto period 3 or not)."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import replace

import numpy as np
import pytest

from bogie import presets
from bogie.dynamics.executors import ProcessExecutor
from bogie.dynamics.sweep import SweepRecord, SweepSpec, chunk_count, seam_distance, sweep_values
from bogie.studies.sweep import SweepOptions, bogie_sweep_spec, speed_grid

pytestmark = pytest.mark.slow

GRIDS = {"down": (140.0, 110.0, -0.5), "up": (60.0, 140.0, 0.5), "both": (60.0, 140.0, 0.5)}
CASES = [(preset, direction) for preset in ("gao2012-v1", "reference") for direction in GRIDS]


def motion_differences(
    one: Sequence[SweepRecord], other: Sequence[SweepRecord]
) -> set[tuple[str, float]]:
    """The (direction, speed) where two sweeps of one grid show different motions: another
    label, or periodic section points further apart than 1e-6 of the amplitude."""
    key = lambda r: (r.direction, r.index)  # noqa: E731
    assert [key(r) for r in sorted(one, key=key)] == [key(r) for r in sorted(other, key=key)]
    found = set()
    for a, b in zip(sorted(one, key=key), sorted(other, key=key), strict=True):
        assert a.value == b.value
        label = a.classification.label
        if label != b.classification.label or (
            a.classification.kind == "periodic" and seam_distance(a, b) > 1e-6
        ):
            found.add((a.direction, a.value))
    return found


def sweep_spec(preset: str, direction: str) -> SweepSpec:
    """The sweep of ``direction``'s grid at the sweep's defaults."""
    v_start, v_end, dv = GRIDS[direction]
    return bogie_sweep_spec(presets.get(preset), SweepOptions(v_start=v_start, v_end=v_end, dv=dv))


def sequential(preset: str, direction: str, scale: float = 1.0) -> list[SweepRecord]:
    spec = sweep_spec(preset, direction)
    spec = replace(spec, disturbance=spec.disturbance * scale)
    return list(sweep_values(spec, speed_grid(*GRIDS[direction]).tolist(), direction))


def rounding_decided(
    preset: str, direction: str, path: Sequence[SweepRecord]
) -> set[tuple[str, float]]:
    """The speeds where the sequential path changes when its start changes by 1e-12."""
    found: set[tuple[str, float]] = set()
    for scale in (1 + 1e-12, 1 - 1e-12, 1 + 3e-12):
        found |= motion_differences(path, sequential(preset, direction, scale))
    return found


@pytest.fixture(scope="module")
def pools() -> Iterator[dict[int, ProcessExecutor]]:
    with ProcessExecutor(2) as two, ProcessExecutor(4) as four:
        yield {2: two, 4: four}


@pytest.mark.parametrize(("preset", "direction"), CASES)
def test_parallel_sweeps_follow_the_sequential_path(
    preset: str, direction: str, pools: dict[int, ProcessExecutor]
) -> None:
    path = sequential(preset, direction)
    spec = sweep_spec(preset, direction)
    grid = speed_grid(*GRIDS[direction]).tolist()
    differences = {}
    for workers, pool in pools.items():
        records = list(sweep_values(spec, grid, direction, executor=pool))
        chunks = chunk_count(workers, 2 if direction == "both" else 1)
        assert {r.chunk for r in records} == set(range(chunks))
        differences[workers] = motion_differences(path, records)
    if any(differences.values()):
        decided = rounding_decided(preset, direction, path)
        for workers, found in differences.items():
            assert found <= decided, (workers, sorted(found - decided))
        assert len(decided) <= 0.05 * len(path), sorted(decided)


def test_a_seam_where_two_attractors_coexist_is_recomputed(
    pools: dict[int, ProcessExecutor],
) -> None:
    # gao2012-v1 140 -> 110 down: the path stays on period 3 to 117 m/s; the second chunk, started
    # cold at 126.5, finds period 1 and is recomputed until the paths meet again (112.5).
    path = sequential("gao2012-v1", "down")
    records = list(
        sweep_values(
            sweep_spec("gao2012-v1", "down"),
            speed_grid(*GRIDS["down"]).tolist(),
            "down",
            executor=pools[2],
        )
    )
    assert not motion_differences(path, records)
    recomputed = [r.value for r in records if r.recomputed]
    assert (recomputed[0], recomputed[-1]) == (125.0, 112.5)
    assert {r.classification.label for r in records if 117.0 <= r.value <= 125.0} == {
        "periodic 3/3, symmetric"
    }
    assert np.all([r.chunk == (r.value < 125.25) for r in records])
