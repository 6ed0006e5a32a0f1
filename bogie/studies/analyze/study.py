"""Analyze: the attractor at one speed, its phase portrait, Poincaré maps, power spectrum and
(optionally) Lyapunov exponents."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

from bogie.errors import IntegrationError
from bogie.studies.analyze import AnalyzeOptions, analyze
from bogie.studies.analyze.format import AnalysisDocument
from bogie.studies.cost import integration_cpu_seconds, lyapunov_cpu_seconds
from bogie.studies.figure_style import dominant_frequency
from bogie.studies.registry import Cost, Record, Study, register


def records(options: AnalyzeOptions) -> Iterator[Record]:
    analysis = analyze(options.params.build(), options)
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
        rank=30,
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
        record_model=AnalysisDocument,  # (its one record is its document)
        document_model=AnalysisDocument,
        from_document=from_document,
    )
)
