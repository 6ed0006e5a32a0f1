"""What a user runs: simulations (``bogie.simulate``); sweeps, analyses, continuation and
calibration build on them, each declared once in ``bogie.studies.declarations``."""

from typing import TYPE_CHECKING

from bogie.lazy import exports

if TYPE_CHECKING:  # the exports, each imported on first use (bogie.lazy)
    from bogie.studies.simulate import SECTIONS as SECTIONS
    from bogie.studies.simulate import SimulationResult as SimulationResult
else:
    __getattr__, __dir__, __all__ = exports(__name__, __file__)
