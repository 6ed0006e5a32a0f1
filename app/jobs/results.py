"""A job's full result, assembled from its stored records: the versioned JSON documents of the
core (``bogie.sweep``, ``bogie.analysis``, ``bogie.lyapunov``, ``bogie.continuation``) and CSV
of the points. A running job's result holds the records so far."""

from __future__ import annotations

import csv
import io
from typing import Any

from app.jobs.specs import CalibrationJobCreate, ContinuationJobCreate, SweepJobCreate, parse_spec
from app.jobs.store import Job
from bogie.studies.branches import continuation_document
from bogie.studies.calibrate import calibration_document, evaluations_csv_rows
from bogie.studies.sweep import FORMAT_VERSION, SweepResult


def _job_header(job: Job) -> dict[str, Any]:
    return {"id": job.id, "kind": job.kind, "status": job.status.value,
            "complete": job.status.value == "succeeded", "records": job.records}  # fmt: skip


def _sweep(job: Job, records: list[dict[str, Any]]) -> SweepResult:
    spec = parse_spec(job.spec)
    assert isinstance(spec, SweepJobCreate)
    return SweepResult.from_dict({
        "format": "bogie.sweep", "version": FORMAT_VERSION,
        "params": spec.params.build().model_dump(), "settings": job.spec,
        "components": list(spec.keep), "records": records,
    })  # fmt: skip


def result_document(job: Job, records: list[dict[str, Any]]) -> dict[str, Any]:
    """The result as one JSON document, with a ``job`` entry (id, status, complete)."""
    if job.kind == "sweep":
        document = _sweep(job, records).to_dict()
    elif job.kind == "continuation":
        spec = parse_spec(job.spec)
        assert isinstance(spec, ContinuationJobCreate)
        document = continuation_document(job.spec, records, spec.params.build())
    elif job.kind == "calibration":
        spec = parse_spec(job.spec)
        assert isinstance(spec, CalibrationJobCreate)
        document = calibration_document(spec.request().as_dict(), records)
    else:  # analysis, lyapunov: one record, the core's document
        document = dict(records[0]) if records else {"format": f"bogie.{job.kind}"}
    document["job"] = _job_header(job)
    return document


def result_csv(job: Job, records: list[dict[str, Any]]) -> str:
    """The points as CSV: section points (sweep, analysis), branch points (continuation),
    running estimates (lyapunov), evaluations (calibration)."""
    if job.kind == "sweep":
        return _sweep(job, records).to_csv()
    out = io.StringIO()
    writer = csv.writer(out)
    if job.kind == "continuation":
        writer.writerow(["branch", "speed", "period", "symmetric", "stable", "label", "kind",
                         "max_abs_yw1", "max_abs_yt", "leading_multiplier_modulus"])  # fmt: skip
        for r in records:
            if r.get("type") == "orbit":
                leading = abs(complex(*r["multipliers"][0])) if r["multipliers"] else ""
                special = r["special"] or {}
                writer.writerow([r["branch"], f"{r['value']:.10g}", f"{r['period']:.10g}",
                                 r["symmetric"], r["stable"], special.get("label", ""),
                                 special.get("kind", ""), f"{r['max_abs_yw1']:.10g}",
                                 f"{r['peaks'][4]:.10g}", leading])  # fmt: skip
    elif job.kind == "analysis" and records:
        sections = {1: records[0]["sigma1"], 2: records[0]["sigma2"]}
        names = list(sections[1])
        writer.writerow(["section", *names])
        for number, points in sections.items():
            for row in zip(*(points[name] for name in names), strict=True):
                writer.writerow([number, *(f"{v:.12g}" for v in row)])
    elif job.kind == "calibration":
        writer.writerows(evaluations_csv_rows(records))
    elif job.kind == "lyapunov" and records:
        estimates = records[0]["lyapunov"]
        writer.writerow(["time", *(f"lambda{k + 1}" for k in range(len(estimates["exponents"])))])
        for time, row in zip(estimates["times"], estimates["running"], strict=True):
            writer.writerow([f"{time:.10g}", *(f"{v:.10g}" for v in row)])
    return out.getvalue()
