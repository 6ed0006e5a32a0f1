"""The generic engine: system interface, compiled Runge-Kutta integration, sections.

Nothing here knows about the bogie; every algorithm is tested on systems with known answers.
"""

from bogie.dynamics.integration import (
    Crossings,
    Outcome,
    Section,
    StepStatistics,
    Trajectory,
    integrate,
)
from bogie.dynamics.system import SYSTEM_FUNCTION, System, system_function
from bogie.dynamics.tableaux import DOP5, DOP853, METHODS, PAIRS, TABLEAUX, RungeKuttaPair

__all__ = [
    "DOP5",
    "DOP853",
    "METHODS",
    "PAIRS",
    "SYSTEM_FUNCTION",
    "TABLEAUX",
    "Crossings",
    "Outcome",
    "RungeKuttaPair",
    "Section",
    "StepStatistics",
    "System",
    "Trajectory",
    "integrate",
    "system_function",
]
