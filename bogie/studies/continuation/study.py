"""Continuation: the tree of periodic branches, from the Hopf point or through the attractor
simulated at a speed, with Floquet multipliers, special points and branch switching."""

from __future__ import annotations

import csv as csv_module
import io
from collections.abc import Iterator, Sequence
from typing import Any

from bogie.studies.continuation import ContinuationOptions, branch_settings, branch_start
from bogie.studies.cost import CYCLE_POINT_CPU, HOPF_CPU, STATIONARY_POINT_CPU
from bogie.studies.registry import Cost, Record, Study, register
from bogie.studies.stationary.format import ContinuationDocument, ContinuationRecord
from bogie.studies.stationary.study import (
    ORBITS,
    document,
    hopf_lines,
    stationary_part,
)


def records(options: ContinuationOptions) -> Iterator[Record]:
    from bogie.studies.branches import tree_records
    from bogie.studies.stationary import hopf_point

    params = options.params.build()
    hopf = hopf_point(params, options)
    yield from stationary_part(options, hopf)
    settings = branch_settings(options)
    start = branch_start(params, options, hopf=hopf, settings=settings)
    yield from tree_records(params, start, settings, switch=options.switch)


def csv(options: Any, records: Sequence[Record]) -> str:
    out = io.StringIO()
    writer = csv_module.writer(out)
    writer.writerow(
        [
            "branch",
            "speed",
            "period",
            "symmetric",
            "stable",
            "label",
            "kind",
            "max_abs_yw1",
            "max_abs_yt",
            "leading_multiplier_modulus",
        ]
    )
    for r in records:
        if r.get("type") == "orbit":
            leading = abs(complex(*r["multipliers"][0])) if r["multipliers"] else ""
            special = r["special"] or {}
            writer.writerow(
                [
                    r["branch"],
                    f"{r['value']:.10g}",
                    f"{r['period']:.10g}",
                    r["symmetric"],
                    r["stable"],
                    special.get("label", ""),
                    special.get("kind", ""),
                    f"{r['max_abs_yw1']:.10g}",
                    f"{r['peaks'][4]:.10g}",
                    leading,
                ]
            )
    return out.getvalue()


def cost(options: ContinuationOptions, workers: int = 1) -> Cost:
    points = options.locus_points()
    # The Hopf point, the root locus and the points of the branches (at most).
    cpu = HOPF_CPU + points * STATIONARY_POINT_CPU + options.max_points * CYCLE_POINT_CPU
    return Cost(
        progress=1 + points + options.max_points,
        points=options.max_points,
        grids={"locus_step": ("the root locus", points)},
        cpu_seconds=cpu,
        seconds_field="max_points",
    )


def note(record: Record) -> str | None:
    kind = record.get("type")
    if kind == "hopf":
        return hopf_lines(record)
    if kind == "branch":
        origin = record["origin"]
        return (
            f"branch {record['branch']} ({record['kind']}"
            + (f" of branch {record['mirror_of']}" if record["mirror_of"] is not None else "")
            + (f", from {origin['value']:.6f} m/s" if origin else "")
            + ")"
        )
    if kind == "branch_end":
        return f"branch {record['branch']}: {record['points']} points, {record['reason']}"
    if kind == "orbit" and record["special"] is not None:
        special = record["special"]
        precision = f"+-{special['precision']:.1e}" + (
            "" if special["refined"] else ", not refined"
        )
        return (
            f"  {special['label']} ({special['kind']}) at V = {record['value']:.9f} m/s "
            f"({precision}): period {record['period']:.6f} s, "
            f"max |yw1| {record['max_abs_yw1'] * 1e3:.4f} mm"
        )
    return None


def summary(document: Record) -> str:
    branches = len(document["branches"])
    return f"{len(document['branch_periodic'])} points on {branches} branch" + (
        "es" if branches != 1 else ""
    )


def failed(document: Record) -> bool:
    """The first branch stopped short of the range and the budget."""
    first = document["branches"][:1]
    return any(
        b["end"] is not None
        and not b["end"]["reason"].startswith(("left the parameter range", "budget", "the mirror"))
        for b in first
    )


def figure(document: Record) -> Any:
    from bogie.studies.figures import branch_figure, root_locus_figure

    return [branch_figure(document), root_locus_figure(document)]


STUDY = register(
    Study(
        name="continuation",
        command="continue",
        rank=60,
        title="the tree of periodic branches from the Hopf point (or from a speed)",
        description=ContinuationOptions.__doc__ or "",
        options=ContinuationOptions,
        records=records,
        document=document,
        csv=csv,
        cost=cost,
        summary=summary,
        note=note,
        failed=failed,
        figure=figure,
        unit="points",
        record_model=ContinuationRecord,
        document_model=ContinuationDocument,
        listed=ORBITS,
    )
)
