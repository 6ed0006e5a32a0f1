"""The generic engine: system interface, compiled Runge-Kutta integration, sections.

Nothing here knows about the bogie; every algorithm is tested on systems with known answers.
"""

from typing import TYPE_CHECKING

from bogie.lazy import exports

if TYPE_CHECKING:  # the exports, each imported on first use (bogie.lazy)
    from bogie.dynamics.integration import Crossings as Crossings
    from bogie.dynamics.integration import Outcome as Outcome
    from bogie.dynamics.integration import Section as Section
    from bogie.dynamics.integration import StepStatistics as StepStatistics
    from bogie.dynamics.integration import Trajectory as Trajectory
    from bogie.dynamics.integration import integrate as integrate
    from bogie.dynamics.system import SYSTEM_FUNCTION as SYSTEM_FUNCTION
    from bogie.dynamics.system import System as System
    from bogie.dynamics.system import system_function as system_function
    from bogie.dynamics.tableaux import DOP5 as DOP5
    from bogie.dynamics.tableaux import DOP853 as DOP853
    from bogie.dynamics.tableaux import METHODS as METHODS
    from bogie.dynamics.tableaux import PAIRS as PAIRS
    from bogie.dynamics.tableaux import TABLEAUX as TABLEAUX
    from bogie.dynamics.tableaux import RungeKuttaPair as RungeKuttaPair
else:
    __getattr__, __dir__, __all__ = exports(__name__, __file__)
