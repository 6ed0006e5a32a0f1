"""Analyze: the attractor at one speed, its phase portrait, Poincaré maps, power spectrum and
(optionally) Lyapunov exponents."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from bogie.errors import IntegrationError
from bogie.studies.figure_style import dominant_frequency
from bogie.studies.options import (
    Components,
    Disturbance,
    Flags,
    Integration,
    Seconds,
    Speed,
    StateName,
    initial_state,
)
from bogie.studies.registry import (
    Cost,
    Record,
    Study,
    integration_cpu_seconds,
    lyapunov_cpu_seconds,
    register,
)


class AnalyzeOptions(Integration):
    """Analyse the attractor at one speed after a transient: phase portrait, Poincaré maps,
    power spectrum and Lyapunov exponents."""

    speed: Speed = Field(json_schema_extra={"example": 100.0})
    transient: Seconds = Field(20.0, description="discarded time [s]")
    record: float = Field(20.0, gt=0, le=1e5, description="analysed time [s]")
    disturbance: Disturbance = Field(
        {"yw1": 0.012}, description="initial state components, the rest zero [m, rad, m/s, rad/s]"
    )
    sample_rate: float = Field(1000.0, ge=1.0, le=1e5, description="samples per second [Hz]")
    components: Components = Field(
        ["yt", "yw1", "dyw1", "pst"],
        min_length=1,
        max_length=14,
        description="sampled state components",
    )
    spectrum_component: Annotated[StateName, Flags(aliases=("--component",))] = Field(
        "yt", description="component whose power spectrum is taken"
    )
    spectrum_method: Literal["welch", "periodogram"] = Field("welch", description="estimator")
    lyapunov: int = Field(0, ge=0, le=14, description="number of Lyapunov exponents (0: none)")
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


def records(options: AnalyzeOptions) -> Iterator[Record]:
    from bogie.studies.analyze import analyze

    analysis = analyze(
        options.params.build(),
        options.speed,
        initial_state(options.disturbance),
        transient=options.transient,
        record=options.record,
        sample_rate=options.sample_rate,
        components=options.components,
        spectrum_component=options.spectrum_component,
        spectrum_method=options.spectrum_method,
        lyapunov=options.lyapunov,
        lyapunov_interval=options.interval,
        lyapunov_check=options.check,
        method=options.method,
        rtol=options.rtol,
        atol=options.atol,
    )
    yield analysis.to_dict()  # kept, with what was computed before a failure
    if not analysis.attractor.success:
        raise IntegrationError(
            f"the integration at {options.speed} m/s failed: {analysis.attractor.message}"
        )


def document(options: Any, records: Sequence[Record]) -> Record:
    return dict(records[0]) if records else {"format": "bogie.analysis"}


def from_document(document: Record) -> Any:
    """The :class:`Analysis` of the document; None for a job's without its record."""
    from bogie.studies.analyze import Analysis

    return Analysis.from_dict(document) if "version" in document else None


def csv(options: Any, records: Sequence[Record]) -> str:
    if not records:
        return ""
    sections = {1: records[0]["sigma1"], 2: records[0]["sigma2"]}
    names = list(sections[1])
    lines = [",".join(["section", *names])]
    for number, points in sections.items():
        for row in zip(*(points[name] for name in names), strict=True):
            lines.append(",".join([str(number), *(f"{v:.12g}" for v in row)]))
    return "\r\n".join(lines) + "\r\n"


def cost(options: AnalyzeOptions, workers: int = 1) -> Cost:
    # The Lyapunov exponents integrate the recording again with k tangent vectors.
    check = options.check and options.lyapunov > 0
    seconds = options.transient + options.record * (1 + options.lyapunov + 2 * check)
    sampled = options.record * options.sample_rate * len(options.components)
    cpu = integration_cpu_seconds(
        options.speed, options.transient + options.record, options, sampled
    )
    if not options.lyapunov:
        return Cost(
            progress=1,
            simulated_seconds=seconds,
            samples=sampled,
            cpu_seconds=cpu,
            samples_options="sample_rate, record or components",
        )
    cpu += lyapunov_cpu_seconds(
        options.speed, options, options.lyapunov, options.record, options.interval, check
    )
    # The running estimates: one row of k values per re-orthonormalisation.
    estimates = options.record / options.interval * (options.lyapunov + 1)
    field = "interval" if estimates > sampled else "sample_rate"
    return Cost(
        progress=1,
        simulated_seconds=seconds,
        samples=sampled + estimates,
        samples_field=field,
        cpu_seconds=cpu,
        samples_options="sample_rate, interval (longer), record or components",
    )


def summary(document: Record) -> str:
    lines = [
        f"V = {document['speed']:g} m/s: {document['classification']['label']} "
        f"({document['status']})",
        f"crossings: {len(document['sigma1']['t'])} on Sigma1, "
        f"{len(document['sigma2']['t'])} on Sigma2",
    ]
    spectrum = document["spectrum"]
    if spectrum is not None:
        base = f"{spectrum['base_frequency']:.4f} Hz" if spectrum["base_frequency"] else "none"
        dominant = dominant_frequency(spectrum)
        lines.append(
            f"spectrum of {spectrum['component']}: dominant frequency "
            f"{'none' if dominant is None else f'{dominant:.4f} Hz'}, base frequency {base}, "
            "harmonics "
            f"{spectrum['harmonics']}{' (odd only)' if spectrum['odd_harmonics_only'] else ''}"
            f", broadband fraction {spectrum['broadband_fraction']:.2e}"
            f"{' (broadband)' if spectrum['broadband'] else ' (lines)'}"
        )
    lines += lyapunov_lines(document)
    return "\n".join(lines)


def lyapunov_lines(document: Record) -> list[str]:
    lines = []
    if document["lyapunov"] is not None:
        result = document["lyapunov"]
        pairs = zip(result["exponents"], result["error"], strict=True)
        values = ", ".join(f"{v:+.4f} ± {e:.4f}" for v, e in pairs)
        lines.append(f"Lyapunov exponents [1/s]: {values}")
    if document["lyapunov_check"] is not None:
        lines.append(
            "largest exponent from two trajectories: "
            f"{document['lyapunov_check']['exponents'][0]:+.4f} 1/s"
        )
    return lines


def failed(document: Record) -> bool:
    return document.get("status") != "success"


def figure(document: Record) -> Any:
    from bogie.studies.figures import analysis_figure

    return analysis_figure(document)


STUDY = register(
    Study(
        name="analysis",
        command="analyze",
        title="phase portrait, Poincaré maps, spectrum and Lyapunov exponents at one speed",
        description=AnalyzeOptions.__doc__ or "",
        options=AnalyzeOptions,
        records=records,
        document=document,
        csv=csv,
        cost=cost,
        summary=summary,
        failed=failed,
        figure=figure,
        format="bogie.analysis",
        from_document=from_document,
    )
)
