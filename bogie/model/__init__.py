"""The bogie model: parameters, presets, compiled vector field, Jacobian, the system object."""

from typing import TYPE_CHECKING

from bogie.lazy import exports

if TYPE_CHECKING:  # the exports, each imported on first use (bogie.lazy)
    from bogie.model import presets as presets
    from bogie.model.layout import STATE_NAMES as STATE_NAMES
    from bogie.model.layout import VECTOR_LAYOUT as VECTOR_LAYOUT
    from bogie.model.layout import state as state
    from bogie.model.params import PARAMETER_NAMES as PARAMETER_NAMES
    from bogie.model.params import BogieParams as BogieParams
    from bogie.model.system import BOGIE as BOGIE
    from bogie.model.system import jacobian as jacobian
    from bogie.model.system import rhs as rhs
else:
    __getattr__, __dir__, __all__ = exports(__name__, __file__)
