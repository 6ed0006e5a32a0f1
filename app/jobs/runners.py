"""How a job runs: its study's ``run`` (``bogie.studies.registry``), the records that follow
the stored ones, on the service's executor. A sweep hands its chunks to the executor (they run
in parallel), a calibration its evaluations; the other studies are one task each. Every study
resumes after its stored records (the study's docstring says how).

A numerical failure fails the job (with the reason; an analysis keeps its record). In a sweep
it is data: that speed's record says so, the next speed starts again from the disturbance,
and the job goes on.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

from app.jobs.specs import parse_spec
from bogie.dynamics.executors import Executor
from bogie.studies import registry

Record = dict[str, Any]


def run_job(
    spec: dict[str, Any], executor: Executor, done: Sequence[Record] = ()
) -> Iterator[Record]:
    """The records of the stored job spec ``spec`` that follow the stored ones ``done``."""
    return registry.get(spec["kind"]).run(parse_spec(spec), executor, done)
