"""Analysis of the bogie's motion at one speed: the evidence that tells periodic from chaotic
motion (views 7 to 11 of ``docs/figures.md``).

JSON format ``bogie.analysis`` version 1: as :mod:`bogie.studies.analyze.format` declares it.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
from numpy.typing import ArrayLike
from pydantic import Field, model_validator

from bogie.dynamics.analysis import AttractorRecord, record_attractor
from bogie.dynamics.classify import Classification, ClassifyOptions
from bogie.dynamics.integration import Crossings, StepStatistics
from bogie.dynamics.lyapunov import (
    LyapunovResult,
    lyapunov_spectrum,
    maximal_exponent_two_trajectories,
)
from bogie.errors import InputError
from bogie.model.params import BogieParams
from bogie.model.system import BOGIE, STATE_INDEX
from bogie.studies.options import (
    CHECK_ATOL,
    CHECK_RTOL,
    Components,
    Disturbance,
    Flags,
    Integration,
    Seconds,
    Speed,
    StateName,
    form,
    initial_state,
)
from bogie.studies.simulate import SECTIONS
from bogie.studies.sweep import DEFAULT_KEEP

if TYPE_CHECKING:  # (scipy.signal, imported on first use: the registry reads the options here)
    from bogie.dynamics.spectra import Spectrum

FORMAT_VERSION = 1
DEFAULT_COMPONENTS = ("yt", "yw1", "dyw1", "pst")


class AnalyzeOptions(Integration):
    """Analyse the attractor at one speed after a transient: phase portrait, Poincaré maps,
    power spectrum and Lyapunov exponents."""

    speed: Speed = Field(json_schema_extra={"example": 100.0})
    # (The form hints lay out the analysis a click on a sweep's point runs: from the state the
    # sweep left there, already on its attractor, so a short transient does.)
    transient: Seconds = Field(
        20.0,
        description="discarded time [s]",
        json_schema_extra=form("transient [s]", 1, start=5.0),
    )
    record: float = Field(
        20.0,
        gt=0,
        le=1e5,
        description="analysed time [s]",
        json_schema_extra=form("recorded [s]", 1),
    )
    disturbance: Disturbance = Field(
        {"yw1": 0.012}, description="initial state components, the rest zero [m, rad, m/s, rad/s]"
    )
    sample_rate: float = Field(
        1000.0,
        ge=1.0,
        le=1e5,
        description="samples per second [Hz]",
        json_schema_extra=form("samples [Hz]", 1, start=200.0),
    )
    components: Components = Field(
        list(DEFAULT_COMPONENTS),
        min_length=1,
        max_length=14,
        description="sampled state components",
    )
    spectrum_component: Annotated[StateName, Flags(aliases=("--component",))] = Field(
        "yt", description="component whose power spectrum is taken"
    )
    spectrum_method: Literal["welch", "periodogram"] = Field("welch", description="estimator")
    lyapunov: int = Field(
        0,
        ge=0,
        le=14,
        description="number of Lyapunov exponents (0: none)",
        json_schema_extra=form("Lyapunov exponents", 1, start=3),
    )
    interval: float = Field(0.5, gt=0, le=100, description="re-orthonormalisation interval [s]")
    check: bool = Field(False, description="also the largest exponent from two trajectories")

    @model_validator(mode="after")
    def _interval_within_record(self) -> AnalyzeOptions:
        if (self.lyapunov or self.check) and self.interval > self.record:
            raise ValueError(
                f"interval ({self.interval} s) must not exceed record "
                f"({self.record} s) when Lyapunov exponents are computed"
            )
        return self


@dataclass
class Analysis:
    """The motion at one speed: recorded attractor, spectrum, Lyapunov exponents."""

    speed: float
    params: BogieParams
    attractor: AttractorRecord  # the recorded motion (``record`` is its duration elsewhere)
    spectrum: Spectrum | None
    spectrum_component: str
    lyapunov: LyapunovResult | None = None
    lyapunov_check: LyapunovResult | None = None
    components: tuple[str, ...] = DEFAULT_COMPONENTS
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def record(self) -> AttractorRecord:
        """Deprecated name of :attr:`attractor` (``record`` means the recorded seconds)."""
        warnings.warn(
            "Analysis.record is deprecated: use Analysis.attractor",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.attractor

    def section_points(self, section: int, names: Iterable[str] = DEFAULT_KEEP) -> dict[str, Any]:
        crossings = self.attractor.crossings.on(section)
        data: dict[str, Any] = {"t": crossings.t.tolist()}
        for name in names:
            data[name] = crossings.y[:, STATE_INDEX[name]].tolist()
        return data

    def to_dict(self) -> dict[str, Any]:
        trajectory: dict[str, Any] = {"t": self.attractor.t.tolist()}
        for name in self.components:
            trajectory[name] = self.attractor.y[:, STATE_INDEX[name]].tolist()
        spectrum = None
        if self.spectrum is not None:
            spectrum = {"component": self.spectrum_component, **self.spectrum.as_dict()}
        return {
            "format": "bogie.analysis",
            "version": FORMAT_VERSION,
            "speed": self.speed,
            "params": self.params.model_dump(),
            "settings": self.settings,
            "status": self.attractor.status,
            "message": self.attractor.message,
            "classification": self.attractor.classification.as_dict(),
            "amplitude": {
                name: float(self.attractor.amplitudes[STATE_INDEX[name]]) for name in DEFAULT_KEEP
            },
            "trajectory": trajectory,
            "sigma1": self.section_points(1),
            "sigma2": self.section_points(2),
            "spectrum": spectrum,
            "lyapunov": self.lyapunov.as_dict() if self.lyapunov else None,
            "lyapunov_check": self.lyapunov_check.as_dict() if self.lyapunov_check else None,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Analysis:
        """An analysis read back from the ``bogie.analysis`` JSON format, the inverse of
        :meth:`to_dict` (``Analysis.from_dict(d).to_dict() == d``). The document keeps the
        sampled ``components``, the sections' points and the amplitudes of the components
        ``DEFAULT_KEEP``: the other components of the samples, crossings and amplitudes read as
        NaN, and so do the states after the transient and at the end (the attractor's and the
        Lyapunov runs'); the step statistics, which it does not keep either, as zero."""
        if data.get("format") != "bogie.analysis" or data.get("version") != FORMAT_VERSION:
            raise InputError(
                f"not a bogie.analysis version {FORMAT_VERSION} document: format "
                f"{data.get('format')!r}, version {data.get('version')!r}"
            )
        n = BOGIE.dimension
        trajectory = data["trajectory"]
        components = tuple(name for name in trajectory if name != "t")
        t = np.asarray(trajectory["t"], dtype=np.float64)
        y = np.full((t.size, n), np.nan)
        for name in components:
            y[:, STATE_INDEX[name]] = trajectory[name]
        # The crossings of both sections in time order (each section's own order kept).
        times, states, numbers = [], [], []
        for number in (1, 2):
            points = data[f"sigma{number}"]
            times.append(np.asarray(points["t"], dtype=np.float64))
            states.append(np.full((times[-1].size, n), np.nan))
            for name in points:
                if name != "t":
                    states[-1][:, STATE_INDEX[name]] = points[name]
            numbers.append(np.full(times[-1].size, number, dtype=np.int8))
        order = np.argsort(np.concatenate(times), kind="stable")
        crossings = Crossings(
            np.concatenate(times)[order],
            np.concatenate(states)[order],
            np.concatenate(numbers)[order],
        )
        amplitudes = np.full(n, np.nan)
        for name, value in data["amplitude"].items():
            amplitudes[STATE_INDEX[name]] = value
        attractor = AttractorRecord(
            t=t,
            y=y,
            crossings=crossings,
            keep=tuple(STATE_INDEX[name] for name in data["amplitude"]),
            classification=Classification.from_dict(data["classification"]),
            amplitudes=amplitudes,
            start_state=np.full(n, np.nan),
            final_state=np.full(n, np.nan),
            status=data["status"],
            message=data["message"],
            stats=StepStatistics(0, 0, 0, 0, 0),
        )
        from bogie.dynamics.spectra import Spectrum  # (scipy.signal, on first use)

        spectrum = data["spectrum"]
        settings = dict(data["settings"])
        return cls(
            speed=data["speed"],
            params=BogieParams(**data["params"]),
            attractor=attractor,
            spectrum=None if spectrum is None else Spectrum.from_dict(spectrum),
            spectrum_component=spectrum["component"]
            if spectrum is not None
            else settings.get("spectrum_component", "yt"),
            lyapunov=_lyapunov_from_dict(data["lyapunov"]),
            lyapunov_check=_lyapunov_from_dict(data["lyapunov_check"]),
            components=components,
            settings=settings,
        )


def _lyapunov_from_dict(data: Mapping[str, Any] | None) -> LyapunovResult | None:
    """A :class:`LyapunovResult` of a document (the inverse of its ``as_dict``, which keeps no
    final state: NaN)."""
    if data is None:
        return None
    exponents = np.asarray(data["exponents"], dtype=np.float64)
    times = np.asarray(data["times"], dtype=np.float64)
    return LyapunovResult(
        exponents=exponents,
        times=times,
        running=np.asarray(data["running"], dtype=np.float64).reshape(times.size, exponents.size),
        error=np.asarray(data["error"], dtype=np.float64),
        final_state=np.full(BOGIE.dimension, np.nan),
        method=data["method"],
    )


def _checked(params: BogieParams) -> None:
    if not isinstance(params, BogieParams):
        raise InputError(f"params must be BogieParams; got {type(params).__name__}")


def analyze(
    params: BogieParams,
    options: AnalyzeOptions,
    y0: ArrayLike | None = None,
    *,
    classify: ClassifyOptions | None = None,
) -> Analysis:
    """Analyse the attractor at ``options.speed`` [m/s] reached from ``y0`` (a full state;
    None: the options' disturbance): discard ``transient`` seconds, record ``record`` seconds
    sampled at ``sample_rate`` [Hz] with the Sigma1/Sigma2 crossings, classify them
    (``classify``: the thresholds; None: the defaults), take the power spectrum of
    ``spectrum_component``, and (``lyapunov = k > 0``) the k largest Lyapunov exponents over
    the recording window, re-orthonormalised every ``interval`` (``check``: also the largest
    one from two nearby trajectories)."""
    _checked(params)
    integrator = options.integrator()
    p = params.to_vector(options.speed)
    start = np.array(initial_state(options.disturbance) if y0 is None else y0, dtype=np.float64)
    keep = tuple(STATE_INDEX[name] for name in DEFAULT_KEEP)
    recorded = record_attractor(
        BOGIE,
        p,
        start,
        transient=options.transient,
        record=options.record,
        section=SECTIONS,
        keep=keep,
        sample_rate=options.sample_rate,
        classify=classify,
        **integrator,
    )
    spectrum = None
    if recorded.success and recorded.t.size >= 16:
        from bogie.dynamics.spectra import power_spectrum

        signal = recorded.y[:, STATE_INDEX[options.spectrum_component]]
        spectrum = power_spectrum(signal, options.sample_rate, method=options.spectrum_method)
    exponents = check = None
    if options.lyapunov > 0 and recorded.success:
        exponents = lyapunov_spectrum(
            BOGIE,
            p,
            recorded.start_state,
            count=options.lyapunov,
            duration=options.record,
            interval=options.interval,
            **integrator,
        )
        if options.check:
            check = maximal_exponent_two_trajectories(
                BOGIE,
                p,
                recorded.start_state,
                duration=options.record,
                interval=options.interval,
                method=options.method,
                rtol=min(options.rtol, CHECK_RTOL),
                atol=min(options.atol, CHECK_ATOL),
            )
    settings = {  # (the document's names)
        "transient": options.transient,
        "record": options.record,
        "sample_rate": options.sample_rate,
        "initial_state": start.tolist(),
        "spectrum_component": options.spectrum_component,
        "spectrum_method": options.spectrum_method,
        "lyapunov": options.lyapunov,
        "lyapunov_interval": options.interval,
        "lyapunov_check": options.check,
        **integrator,
    }
    return Analysis(
        options.speed,
        params,
        recorded,
        spectrum,
        options.spectrum_component,
        exponents,
        check,
        tuple(options.components),
        settings,
    )
