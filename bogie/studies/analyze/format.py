"""The ``bogie.analysis`` JSON format (version 1) as pydantic models: the evidence at one
speed that tells periodic from chaotic motion (views 7 to 11 of docs/figures.md)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from bogie.model.params import BogieParams
from bogie.studies.formats import ClassificationEntry, Entry, LyapunovEntry, Status
from bogie.studies.options import StateName


class PeakEntry(Entry):
    frequency: float = Field(description="refined [Hz]")
    power: float = Field(description="the PSD at the maximum")
    harmonic: int | None = Field(description="its order of f0 (none on a broadband spectrum)")


class SpectrumEntry(Entry):
    """The power spectrum of one component with its lines."""

    component: StateName
    method: str
    resolution: float = Field(description="bin spacing [Hz]")
    peaks: list[PeakEntry]
    dominant_frequency: float | None = Field(description="the highest peak's [Hz]")
    base_frequency: float | None = Field(description="f0 of a line spectrum [Hz]")
    harmonics: list[int] = Field(description="the orders found")
    odd_harmonics_only: bool
    broadband_fraction: float = Field(description="the share of power outside the lines")
    broadband: bool
    frequency: list[float] = Field(description="[Hz]")
    power: list[float] = Field(description="PSD [unit^2/Hz]")


class AnalysisDocument(Entry):
    """One speed: trajectory, sections, spectrum and Lyapunov exponents."""

    format: Literal["bogie.analysis"]
    version: Literal[1]
    speed: float = Field(description="[m/s]")
    params: BogieParams
    settings: dict[str, Any] = Field(description="the options it was computed with")
    status: Status
    message: str
    classification: ClassificationEntry
    amplitude: dict[StateName, float] = Field(description="max |value| while recording")
    trajectory: dict[str, list[float]] = Field(
        description="t [s] and the sampled components after the transient"
    )
    sigma1: dict[str, list[float]] = Field(description="t and the components at Σ1 crossings")
    sigma2: dict[str, list[float]] = Field(description="at Σ2 crossings")
    spectrum: SpectrumEntry | None
    lyapunov: LyapunovEntry | None
    lyapunov_check: LyapunovEntry | None = Field(
        description="the largest exponent from a second trajectory"
    )
