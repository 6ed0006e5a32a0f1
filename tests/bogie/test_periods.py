"""The compiled period search finds what the readable reference in the classifier finds, on
sequences of every kind the classifier meets: cycles of one to many points with noise about
the tolerance, cycles still settling, sections interleaved in repeating and broken patterns,
and irregular clouds."""

from __future__ import annotations

import numpy as np
import pytest

from bogie.dynamics import periods
from bogie.dynamics.classify import ClassifyOptions, _interleaved, _joint_period, _period

OPTIONS = (
    ClassifyOptions(),
    ClassifyOptions(min_repeats=1, max_period=4),
    ClassifyOptions(min_repeats=3, cluster_tol=1e-2, settle_ratio=1.5),
)


def rules(options: ClassifyOptions) -> tuple[int, int, float, float]:
    return options.max_period, options.min_repeats, options.cluster_tol, options.settle_ratio


def sequences(rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """(points in time order, their sections) of cycles, settling cycles and clouds."""
    found = []
    for _ in range(400):
        count = int(rng.integers(0, 90))
        cycle = int(rng.integers(1, 7))
        width = int(rng.integers(1, 4))
        shape = rng.uniform(-1, 1, (cycle, width))
        points = shape[np.arange(count) % cycle]
        kind = rng.integers(4)
        if kind == 0:  # noise about the tolerance
            points = points + rng.normal(0, rng.choice([1e-4, 1e-3, 3e-3]), points.shape)
        elif kind == 1:  # settling onto the cycle by a factor a point
            factor = rng.uniform(0.8, 0.97)
            points = points + factor ** np.arange(count)[:, None] * rng.normal(0, 0.3, width)
        elif kind == 2:  # a cloud
            points = rng.uniform(-1, 1, (count, width))
        pattern = rng.integers(1, 3, int(rng.integers(1, 4)))
        labels = pattern[np.arange(count) % pattern.size]
        if rng.random() < 0.2 and count:  # a broken pattern
            labels[rng.integers(count)] = 3 - labels[rng.integers(count)]
        found.append((np.ascontiguousarray(points, dtype=np.float64), labels.astype(np.int64)))
    return found


@pytest.mark.parametrize("options", OPTIONS)
def test_the_compiled_period_search_finds_the_references_periods(
    options: ClassifyOptions,
) -> None:
    rng = np.random.default_rng(11)
    periodic = 0
    for points, labels in sequences(rng):
        first, second = points[labels == 1], points[labels != 1]
        expected = _joint_period(first, second, labels, options)
        assert np.array_equal(_interleaved(first, second, labels)[0], points)
        found = periods.joint_period(points, labels, *rules(options))
        assert (None if found[0] < 0 else found) == expected, (points, labels)
        alone = periods.period(points, *rules(options))
        assert (None if alone < 0 else alone) == _period(points, options)
        periodic += expected is not None
    assert 40 < periodic < 300  # (both answers are met often)
