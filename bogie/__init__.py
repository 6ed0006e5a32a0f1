"""bogie-lab: nonlinear lateral dynamics of a railway bogie.

    >>> import bogie
    >>> params = bogie.presets.get("reference")
    >>> result = bogie.simulate(params, 100.0, bogie.state(yw1=0.012), 10.0)

Layers (each imports only those below it): ``bogie.studies`` (what a user runs),
``bogie.model`` (the bogie as one system), ``bogie.dynamics`` (the generic engine).
"""

from typing import TYPE_CHECKING

from bogie.lazy import exports

__version__ = "0.1.0"

if TYPE_CHECKING:  # the exports, each imported on first use (bogie.lazy)
    from bogie.errors import BogieError as BogieError
    from bogie.errors import ConvergenceError as ConvergenceError
    from bogie.errors import InputError as InputError
    from bogie.errors import IntegrationError as IntegrationError
    from bogie.errors import ParameterError as ParameterError
    from bogie.errors import PresetNotFoundError as PresetNotFoundError
    from bogie.model import presets as presets
    from bogie.model.layout import STATE_NAMES as STATE_NAMES
    from bogie.model.layout import state as state
    from bogie.model.params import BogieParams as BogieParams
    from bogie.model.system import BOGIE as BOGIE
    from bogie.model.system import jacobian as jacobian
    from bogie.model.system import rhs as rhs
    from bogie.studies.simulate import SimulationResult as SimulationResult
    from bogie.studies.simulate import simulate as simulate
else:
    __getattr__, __dir__, __all__ = exports(__name__, __file__)
