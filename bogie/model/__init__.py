"""The bogie model: parameters, presets, compiled vector field, Jacobian, the system object."""

from bogie.model import presets
from bogie.model.layout import STATE_NAMES, VECTOR_LAYOUT
from bogie.model.params import PARAMETER_NAMES, BogieParams
from bogie.model.system import BOGIE, jacobian, rhs, state

__all__ = [
    "BOGIE",
    "PARAMETER_NAMES",
    "STATE_NAMES",
    "VECTOR_LAYOUT",
    "BogieParams",
    "jacobian",
    "presets",
    "rhs",
    "state",
]
