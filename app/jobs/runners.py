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

from bogie.dynamics.executors import Executor
from bogie.studies import registry

Record = dict[str, Any]


def run_job(
    kind: str, options: Any, executor: Executor, done: Sequence[Record] = ()
) -> Iterator[Record]:
    """The records of a job of study ``kind`` with its validated request ``options`` (the
    submitted one, or ``app.jobs.specs.parse_spec`` of the stored one) that follow the stored
    ones ``done``."""
    return registry.get(kind).run(options, executor, done)
