"""The bogie as one :class:`bogie.dynamics.System`, and conveniences around its vector field."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.system import System
from bogie.model.derivatives import bogie_jacobian, bogie_variational
from bogie.model.equations import (
    STATE_NAMES,
    bogie_jacobian_complex_step,
    bogie_rhs,
    bogie_switches,
    bogie_variational_complex_step,
)
from bogie.model.layout import STATE_INDEX as STATE_INDEX  # re-exported
from bogie.model.layout import state as state  # re-exported
from bogie.model.params import BogieParams

# The switching functions yw_i^2 - eta^2: the flanges of wheelset i, the side by the sign of yw_i.
SWITCH_NAMES = ("flange of wheelset 1 (yw1^2 - eta^2)", "flange of wheelset 2 (yw2^2 - eta^2)")
SWITCH_SIDES = (STATE_INDEX["yw1"], STATE_INDEX["yw2"])

BOGIE = System(
    name="bogie",
    state_names=STATE_NAMES,
    rhs=bogie_rhs,
    jacobian=bogie_jacobian,
    switches=bogie_switches,
    n_switches=2,
    switch_names=SWITCH_NAMES,
    switch_sides=SWITCH_SIDES,
    symmetry=-np.eye(len(STATE_NAMES)),
    variational=bogie_variational,
    importable_as="bogie.model.system:BOGIE",
)

# The same field with its derivatives by complex step (exact to rounding, 10 times slower): the
# reference the analytic Jacobian is tested against, and the baseline of the benchmarks.
BOGIE_COMPLEX_STEP = System(
    name="bogie (complex-step derivatives)",
    state_names=STATE_NAMES,
    rhs=bogie_rhs,
    jacobian=bogie_jacobian_complex_step,
    switches=bogie_switches,
    n_switches=2,
    switch_names=SWITCH_NAMES,
    switch_sides=SWITCH_SIDES,
    symmetry=-np.eye(len(STATE_NAMES)),
    variational=bogie_variational_complex_step,
    importable_as="bogie.model.system:BOGIE_COMPLEX_STEP",
)


def rhs(y: ArrayLike, V: float, params: BogieParams) -> NDArray[np.float64]:
    """``dy/dt`` of the bogie at state ``y`` (14,) and speed ``V`` [m/s]; shape (14,)."""
    return BOGIE.evaluate(np.asarray(y, dtype=np.float64), params.to_vector(V))


def jacobian(y: ArrayLike, V: float, params: BogieParams) -> NDArray[np.float64]:
    """``df/dy`` of the bogie at state ``y`` and speed ``V``; shape (14, 14) [1/s and so on]."""
    return BOGIE.evaluate_jacobian(np.asarray(y, dtype=np.float64), params.to_vector(V))
