"""Starting a branch of periodic orbits from a simulated attractor: the orbit the shooting
converges to is the simulated one (same state and period), it is stable (it is an attractor),
and the branch goes the way asked."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from bogie import presets, state
from bogie.errors import InputError
from bogie.studies.continuation import (
    ContinuationOptions,
    periodic_branch_from_speed,
    simulated_cycle,
)

REFERENCE = presets.get("reference")
START = state(yw1=0.012)  # (the continuation's default disturbance)


def test_the_branch_starts_on_the_simulated_cycle() -> None:
    x0, period = simulated_cycle(REFERENCE, 95.0, START)
    assert period == pytest.approx(1 / 3.1952, rel=1e-3)  # the hunting line of the analysis
    branch = periodic_branch_from_speed(REFERENCE, ContinuationOptions(from_speed=95.0))
    first = next(branch)
    assert first.value == 95.0
    assert first.period == pytest.approx(period, rel=1e-6)
    assert np.max(np.abs(first.state - x0)) <= 1e-6 * np.max(np.abs(x0))
    assert first.stable and first.trivial_multiplier_error < 1e-6
    speeds = [next(branch).value for _ in range(3)]
    assert speeds == sorted(speeds) and speeds[0] > 95.0
    down = periodic_branch_from_speed(
        REFERENCE, ContinuationOptions(from_speed=95.0, toward="down")
    )
    next(down)
    assert next(down).value < 95.0


def test_motion_that_is_not_periodic_cannot_start_a_branch() -> None:
    with pytest.raises(InputError, match="not periodic"):
        simulated_cycle(REFERENCE, 125.0, START)  # chaotic from 12 mm (the analysis at 125 m/s)
    with pytest.raises(ValidationError, match="toward"):
        ContinuationOptions(from_speed=95.0, toward="sideways")
    with pytest.raises(InputError, match="from_speed"):
        next(periodic_branch_from_speed(REFERENCE, ContinuationOptions()))
