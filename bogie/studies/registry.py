"""The studies, each declared once: its name, its options model, how it runs, the document
and the CSV it builds, and what it costs. The CLI's subcommands, the service's job kinds, its
limits and results, and the page's forms are derived from these declarations (in the manner
of scipy's method tables), so one study added here appears in all of them.

A study runs as ``run(options, executor, done)``: the records that follow the stored ones
``done`` (resumption is the core's: the CLI's ``--resume`` file and the service's store give
the stored records back). Most studies are deterministic generators of records, run as one
task on the executor and resumed by recomputing and skipping what is stored; a study with
its own parallel or resumable scheme (a sweep, a calibration) gives its own ``run``.
"""

from __future__ import annotations

import importlib
import itertools
import os
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from bogie.dynamics.executors import Executor, Task
from bogie.errors import InputError
from bogie.studies.options import StudyOptions

Record = dict[str, Any]
# The built-in studies, imported when the registry is first read (each registers itself).
BUILTIN = ("simulate", "sweep", "analyze", "lyapunov", "stationary", "continuation",
           "calibration")  # fmt: skip
# More studies: modules named in this variable (comma-separated) are imported after them, in
# every process that reads the registry (the service's workers too).
PLUGINS = "BOGIE_STUDIES"


@dataclass(frozen=True)
class Cost:
    """What a request will cost, for the service's limits and its progress: ``progress``, the
    steps it counts (about one a record); integrated time [s] (reported on ``seconds_field``);
    speed grids (field -> (what, number of speeds)); continuation ``points``; sampled
    ``samples`` (values kept in memory, reported on ``samples_field``)."""

    progress: int
    simulated_seconds: float = 0.0
    seconds_field: str = "record"
    grids: Mapping[str, tuple[str, int]] = field(default_factory=dict)
    points: int = 0
    samples: float = 0.0
    samples_field: str = "sample_rate"
    cpu_seconds: float = 0.0  # estimated CPU time (reported on seconds_field); 0: not modelled


def cpu_seconds_per_second(speed: float) -> float:
    """Estimated CPU seconds one simulated second of the bogie costs at ``speed`` [m/s]: the
    creep forces (about 1/V) make the motion stiff at low speed, the step shortens with the
    speed at high speed. Fitted (minimax in the log) to measurements on this project's 2-core
    machines from 1 to 300 m/s, both presets, stationary and hunting motion: bench/bench_cost.py
    prints estimate against measured, 0.6 to 1.7 times it at the fit. Hunting costs about twice
    what the stationary motion at the same speed does, so no formula in V alone comes closer."""
    return 8.5e-3 / speed + 2e-4 + 1.2e-5 * speed


# The hunting wavelength of the bogie (its cycles' period is about this over the speed).
HUNTING_WAVELENGTH = 30.0  # [m]: 0.36 s at 85 m/s (reference), 0.38 s at 89 m/s (gao2012)
STATIONARY_POINT_CPU = 1.6e-3  # [s] a point of the root locus: equilibrium and eigenvalues


def cpu_seconds_per_cycle_point(speed: float) -> float:
    """Estimated CPU seconds of one point of a branch of cycles near ``speed`` [m/s]: some 34
    periods' worth of integration (the Newton iterations on the half-period map, with the
    sensitivities). Measured 20 to 29 ms a point over the default continuations of both
    presets (bench/bench_cost.py)."""
    return 34.0 * (HUNTING_WAVELENGTH / speed) * cpu_seconds_per_second(speed)


@dataclass(frozen=True)
class Study:
    """One study. ``records(options)`` is the deterministic record generator of a study run
    as one task (``run`` is derived from it), or ``run`` is given; ``document(options,
    records)`` the study's one versioned JSON document; ``csv(options, records)`` its points
    as CSV text; ``cost(options)``; ``summary(document)`` the lines the CLI prints at the
    end; ``note(record)`` a line printed as a record arrives (a special point), or None;
    ``failed(document)`` whether the CLI exits 1; ``figure(document)`` a Plotly figure (for
    ``--html``), or None; ``from_document(document)`` the core's result object read back from
    the document (a sweep's :class:`SweepResult`; by default the document itself)."""

    name: str
    title: str
    description: str
    options: type[StudyOptions]
    document: Callable[[Any, Sequence[Record]], Record]
    cost: Callable[[Any], Cost]
    records: Callable[[Any], Iterable[Record]] | None = None
    custom_run: Callable[[Any, Executor, Sequence[Record]], Iterator[Record]] | None = None
    csv: Callable[[Any, Sequence[Record]], str] | None = None
    summary: Callable[[Record], str] = lambda document: ""
    note: Callable[[Record], str | None] = lambda record: None
    failed: Callable[[Record], bool] = lambda document: False
    figure: Callable[[Record], Any] | None = None
    command: str | None = None  # the CLI's subcommand, when it is not the name
    unit: str = "records"  # what progress counts
    counts: Callable[[Record], bool] = lambda record: True  # whether a record is progress
    from_document: Callable[[Record], Any] = lambda document: document

    def __post_init__(self) -> None:
        if (self.records is None) == (self.custom_run is None):
            raise TypeError(f"study {self.name}: give records or custom_run, not both")
        # One paragraph (the description is often a docstring).
        object.__setattr__(self, "description", " ".join(self.description.split()))

    @property
    def cli_name(self) -> str:
        return self.command or self.name

    def parse(self, data: Mapping[str, Any]) -> Any:
        """The options model from a JSON-like mapping (pydantic's ValidationError if bad)."""
        return self.options.model_validate(dict(data))

    def run(
        self, options: Any, executor: Executor | None = None, done: Sequence[Record] = ()
    ) -> Iterator[Record]:
        """The records after the stored ones ``done``."""
        from bogie.dynamics.executors import SerialExecutor

        pool = executor or SerialExecutor()
        if self.custom_run is not None:
            yield from self.custom_run(options, pool, done)
            return
        stream = pool.stream([Task(_skipping, (self.records, options, len(done)))])
        try:
            for _, record in stream:
                yield record
        finally:
            getattr(stream, "close", lambda: None)()

    def compute(self, options: Any, executor: Executor | None = None) -> Record:
        """The whole document, computed here (Python's one-call form)."""
        return self.document(options, list(self.run(options, executor)))


def _skipping(
    records: Callable[[Any], Iterable[Record]], options: Any, skip: int
) -> Iterator[Record]:
    """In a worker: the records after the first ``skip`` (deterministic: those are stored)."""
    return itertools.islice(records(options), skip, None)


_STUDIES: dict[str, Study] = {}
_loaded = False


def register(study: Study) -> Study:
    """Add ``study`` (its name must be new)."""
    if study.name in _STUDIES and _STUDIES[study.name] is not study:
        raise ValueError(f"a study named {study.name!r} is registered already")
    _STUDIES[study.name] = study
    return study


def unregister(name: str) -> None:
    """Remove a study (for tests that register their own)."""
    _STUDIES.pop(name, None)


def studies() -> dict[str, Study]:
    """Every registered study by name, the built-in ones first."""
    global _loaded
    if not _loaded:
        _loaded = True
        for name in BUILTIN:
            importlib.import_module(f"bogie.studies.declarations.{name}")
        for module in filter(None, os.environ.get(PLUGINS, "").split(",")):
            try:
                importlib.import_module(module.strip())
            except ImportError as exc:
                raise InputError(f"{PLUGINS}: cannot import {module!r}: {exc}") from exc
    return dict(_STUDIES)


def get(name: str) -> Study:
    found = studies()
    if name not in found:
        raise InputError(f"unknown study {name!r}; known: {', '.join(found)}")
    return found[name]
