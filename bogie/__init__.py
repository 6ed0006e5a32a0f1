"""bogie-lab: nonlinear lateral dynamics of a railway bogie.

    >>> import bogie
    >>> params = bogie.presets.get("reference")
    >>> result = bogie.simulate(params, 100.0, bogie.state(yw1=0.012), 10.0)

Layers (each imports only those below it): ``bogie.studies`` (what a user runs),
``bogie.model`` (the bogie as one system), ``bogie.dynamics`` (the generic engine).
"""

from bogie.errors import (
    BogieError,
    ConvergenceError,
    InputError,
    IntegrationError,
    ParameterError,
    PresetNotFoundError,
)
from bogie.model import BOGIE, STATE_NAMES, BogieParams, jacobian, presets, rhs, state
from bogie.studies import SimulationResult, simulate

__version__ = "0.1.0"

__all__ = [
    "BOGIE",
    "STATE_NAMES",
    "BogieError",
    "BogieParams",
    "ConvergenceError",
    "InputError",
    "IntegrationError",
    "ParameterError",
    "PresetNotFoundError",
    "SimulationResult",
    "jacobian",
    "presets",
    "rhs",
    "simulate",
    "state",
]
