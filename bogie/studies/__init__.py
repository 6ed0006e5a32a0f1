"""What a user runs: simulations now; sweeps, analyses and continuation build on them."""

from bogie.studies.simulate import SECTIONS, SimulationResult, simulate

__all__ = ["SECTIONS", "SimulationResult", "simulate"]
