"""What a user runs: simulations (``bogie.simulate``); sweeps, analyses, continuation and
calibration build on them. Each study is one room, a package here: its options and core
functions, and its declaration in the package's ``study`` module (``bogie.studies.registry``)."""

from typing import TYPE_CHECKING

from bogie.lazy import exports

if TYPE_CHECKING:  # the exports, each imported on first use (bogie.lazy)
    from bogie.studies.simulate import SECTIONS as SECTIONS
    from bogie.studies.simulate import SimulationResult as SimulationResult
else:
    __getattr__, __dir__, __all__ = exports(__name__, __file__)
