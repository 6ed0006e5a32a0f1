"""The bogie as one :class:`bogie.dynamics.System`, and conveniences around its vector field."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bogie.dynamics.system import System
from bogie.errors import InputError
from bogie.model.derivatives import bogie_jacobian, bogie_variational
from bogie.model.equations import (
    STATE_NAMES,
    bogie_jacobian_complex_step,
    bogie_rhs,
    bogie_switches,
    bogie_variational_complex_step,
)
from bogie.model.params import BogieParams

BOGIE = System(
    name="bogie",
    state_names=STATE_NAMES,
    rhs=bogie_rhs,
    jacobian=bogie_jacobian,
    switches=bogie_switches,
    n_switches=2,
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
    symmetry=-np.eye(len(STATE_NAMES)),
    variational=bogie_variational_complex_step,
    importable_as="bogie.model.system:BOGIE_COMPLEX_STEP",
)

STATE_INDEX = {name: index for index, name in enumerate(STATE_NAMES)}


def state(**components: float) -> NDArray[np.float64]:
    """A state vector (14,) from named components, the rest zero: ``state(yw1=0.012)``."""
    y = np.zeros(len(STATE_NAMES))
    for name, value in components.items():
        if name not in STATE_INDEX:
            raise InputError(f"unknown state component {name!r}; known: {', '.join(STATE_NAMES)}")
        y[STATE_INDEX[name]] = float(value)
    return y


def rhs(y: ArrayLike, V: float, params: BogieParams) -> NDArray[np.float64]:
    """``dy/dt`` of the bogie at state ``y`` (14,) and speed ``V`` [m/s]; shape (14,)."""
    return BOGIE.evaluate(np.asarray(y, dtype=np.float64), params.to_vector(V))


def jacobian(y: ArrayLike, V: float, params: BogieParams) -> NDArray[np.float64]:
    """``df/dy`` of the bogie at state ``y`` and speed ``V``; shape (14, 14) [1/s and so on]."""
    return BOGIE.evaluate_jacobian(np.asarray(y, dtype=np.float64), params.to_vector(V))
