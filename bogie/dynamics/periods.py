"""The classifier's period search, compiled: the smallest period of a sequence of section points
(:func:`period`) or of the interleaved crossings of two sections (:func:`joint_period`).

The same rules as the readable reference in :mod:`bogie.dynamics.classify` (``_period``,
``_joint_period`` and ``_repeats``), which the tests hold these to, result for result: a period
repeats where every point of the sequence's tail lies within ``cluster_tol`` of its return a
period later (max norm), or where the returns are settling (their largest miss in each third
of the sequence a factor ``settle_ratio`` below the one before, the last below ten
tolerances). An attractor map classifies every start after every segment, so this search, a
loop over candidate periods of small arrays, is worth compiling. Points must be finite.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

NONE = (-1, -1)  # no period found


@njit(cache=True)
def _tail(count: int, period: int, min_repeats: int) -> int:
    needed = min_repeats * period
    return 0 if count < max(needed, period + 1) else max(needed, count // 2)


@njit(cache=True)
def _repeats(
    points: NDArray[np.float64],
    period: int,
    min_repeats: int,
    cluster_tol: float,
    settle_ratio: float,
) -> bool:
    count, width = points.shape
    length = _tail(count, period, min_repeats)
    if length == 0:
        return False
    size = count - period
    misses = np.empty(size)
    for i in range(size):
        worst = 0.0
        for j in range(width):
            worst = max(worst, abs(points[i + period, j] - points[i, j]))
        misses[i] = worst
    close = True
    for i in range(max(size - (length - period), 0), size):
        if misses[i] > cluster_tol:
            close = False
            break
    if close:
        return True
    if size < max(6 * period, 18):
        return False
    # The largest miss in each of three parts, split as numpy's array_split splits.
    base, extra = divmod(size, 3)
    thirds = np.empty(3)
    begin = 0
    for part in range(3):
        end = begin + base + (1 if part < extra else 0)
        thirds[part] = np.max(misses[begin:end])
        begin = end
    if thirds[2] > 10 * cluster_tol:
        return False
    for part in range(2):
        if not (thirds[part + 1] > 0 and thirds[part] / thirds[part + 1] >= settle_ratio):
            return False
    return True


@njit(cache=True)
def period(
    points: NDArray[np.float64],
    max_period: int,
    min_repeats: int,
    cluster_tol: float,
    settle_ratio: float,
) -> int:
    """The smallest period (in points, at most ``max_period``) of one sequence; -1 if none."""
    for candidate in range(1, max_period + 1):
        if _repeats(points, candidate, min_repeats, cluster_tol, settle_ratio):
            return candidate
    return -1


@njit(cache=True)
def joint_period(
    points: NDArray[np.float64],
    labels: NDArray[np.int64],
    max_period: int,
    min_repeats: int,
    cluster_tol: float,
    settle_ratio: float,
) -> tuple[int, int]:
    """The smallest period of the crossings ``points`` in time order, ``labels`` their
    sections (1 or 2), as (crossings of section 1, of section 2) per period; NONE if none."""
    count = labels.size
    for candidate in range(1, 2 * max_period + 1):
        length = _tail(count, candidate, min_repeats)
        if length == 0:
            break
        start = count - length
        periodic = True
        for i in range(start, count - candidate):
            if labels[i + candidate] != labels[i]:
                periodic = False
                break
        if not periodic:
            continue
        n1 = 0
        for i in range(count - candidate, count):
            n1 += labels[i] == 1
        n2 = candidate - n1
        if max(n1, n2) > max_period or n1 == 0 or n2 == 0:
            continue
        if _repeats(points, candidate, min_repeats, cluster_tol, settle_ratio):
            return n1, n2
    return NONE
