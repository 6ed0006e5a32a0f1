"""The studies, each declared once: its name, its options model, how it runs, the document
and the CSV it builds, and what it costs. The CLI's subcommands, the service's job kinds, its
limits and results, and the page's forms are derived from these declarations (in the manner
of scipy's method tables), so a study, declared once, appears in all of them.

Each built-in study is one room, a subpackage of ``bogie.studies``: its options and core
functions in the package, its declaration in the package's module ``study`` (which registers
it as ``STUDY``). The registry finds the rooms (every subpackage with a ``study`` module) and
lists their studies in the order of their ``rank``; no list of them is kept here.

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
import pkgutil
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, get_args

from pydantic import BaseModel

from bogie.dynamics.executors import Executor, Task
from bogie.errors import InputError
from bogie.studies.options import StudyOptions

Record = dict[str, Any]
# The module of a room that declares its study (``bogie.studies.<room>.study``), imported when
# the registry is first read.
DECLARATION = "study"
# More studies: modules named in this variable (comma-separated) are imported after the
# built-in ones, in every process that reads the registry (the service's workers too), and
# listed after them.
PLUGINS = "BOGIE_STUDIES"


@dataclass(frozen=True)
class Cost:
    """What a request will cost, for the service's limits and its progress: ``progress``, the
    steps it counts (about one a record); integrated time [s] (reported on ``seconds_field``);
    speed grids (field -> (what, number of speeds)); continuation ``points``; ``samples``, the
    values the job stores (sampled series, section points, running estimates; reported on
    ``samples_field``, and ``samples_options`` the options that make them fewer)."""

    progress: int
    simulated_seconds: float = 0.0
    seconds_field: str = "record"
    grids: Mapping[str, tuple[str, int]] = field(default_factory=dict)
    points: int = 0
    samples: float = 0.0
    samples_field: str = "sample_rate"
    samples_options: str = "sample_rate"
    cpu_seconds: float = 0.0  # estimated CPU time (reported on seconds_field); 0: not modelled


# What one of a Cost's ``samples`` weighs in the service's store, for its limits (measured
# beside the constants of the studies' cost physics, bogie/studies/cost.py).
VALUE_BYTES = 27  # JSON of one stored value: 23 (a simulation's samples) to 28 (an analysis')


class CostModel(Protocol):
    """A study's ``cost(options, workers)``: what it costs on an executor of ``workers``."""

    def __call__(self, options: Any, workers: int = 1) -> Cost: ...


@dataclass(frozen=True)
class ListedRecords:
    """How a study's document is written record by record, never held whole: its entry
    ``key`` is the list of the records that ``holds`` selects, each as stored, in their
    order; every other entry is what the study's ``document`` makes of the records with
    ``light`` applied (each cut to what those entries read). The two give the same document
    as ``document`` of the whole records (tests/test_studies.py checks it for each study)."""

    key: str
    holds: Callable[[Record], bool] = lambda record: True
    light: Callable[[Record], Record] = lambda record: record
    # A held record as the document lists it (``entry(options, record)``): a stored record of
    # an older form is written in the document's.
    entry: Callable[[Any, Record], Record] = lambda options, record: record


def same_document(document: Record) -> Record:
    """The reader of a document that has no result object of its own: the document."""
    return document


@dataclass(frozen=True)
class Study:
    """One study. ``records(options)`` is the deterministic record generator of a study run
    as one task (``run`` is derived from it), or ``run`` is given; ``document(options,
    records)`` the study's one versioned JSON document; ``csv(options, records)`` its points
    as CSV text; ``cost(options, workers)`` (:class:`CostModel`); ``summary(document)`` the
    lines the CLI prints at the end; ``note(record)`` a line printed as a record arrives (a
    special point), or None; ``failed(document)`` whether the CLI exits 1;
    ``figure(document)`` a Plotly figure (for ``--html``), or None; ``format`` the name its
    document carries in its ``format`` entry (``"bogie.sweep"``), and ``from_document(document)``
    the reader of that format: the core's result object read back from the document (a
    sweep's :class:`SweepResult`; by default the document itself), which :func:`read` and the
    service's client use; ``listed`` (:class:`ListedRecords`) how its document is written
    record by record, where it lists its records (None: it is assembled whole); ``rank``
    where it is listed (:func:`studies`). ``record_model`` and ``document_model``: its
    records and its document as pydantic types (the room's ``format`` module), which the
    service's OpenAPI schema serves; ``format`` is then the document model's ``format``."""

    name: str
    title: str
    description: str
    options: type[StudyOptions]
    document: Callable[[Any, Sequence[Record]], Record]
    cost: CostModel
    records: Callable[[Any], Iterable[Record]] | None = None
    custom_run: Callable[[Any, Executor, Sequence[Record]], Iterator[Record]] | None = None
    csv: Callable[[Any, Sequence[Record]], str] | None = None
    summary: Callable[[Record], str] = lambda document: ""
    note: Callable[[Record], str | None] = lambda record: None
    failed: Callable[[Record], bool] = lambda document: False
    figure: Callable[[Record], Any] | None = None
    command: str | None = None  # the CLI's subcommand, when it is not the name
    # Where it is listed (the CLI's subcommands, the service's studies, the docs): the built-in
    # studies by rank, then the plugins by rank (equal ranks in the order they were imported).
    rank: int = 0
    unit: str = "records"  # what progress counts
    counts: Callable[[Record], bool] = lambda record: True  # whether a record is progress
    format: str | None = None
    from_document: Callable[[Record], Any] = same_document
    listed: ListedRecords | None = None
    record_model: Any = None  # (a model, or an annotated union of them)
    document_model: type[BaseModel] | None = None

    def __post_init__(self) -> None:
        if (self.records is None) == (self.custom_run is None):
            raise TypeError(f"study {self.name}: give records or custom_run, not both")
        if self.document_model is not None:
            (named,) = get_args(self.document_model.model_fields["format"].annotation)
            if self.format not in (None, named):
                raise TypeError(f"study {self.name}: format {self.format!r}, its model's {named!r}")
            object.__setattr__(self, "format", named)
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
_ROOMS: dict[str, str] = {}  # a built-in study's name -> its room
_loaded = False


def register(study: Study) -> Study:
    """Add ``study`` (its name must be new; a document format it shares with another study,
    as the stationary study shares the continuation's, must have the same reader)."""
    if study.name in _STUDIES and _STUDIES[study.name] is not study:
        raise ValueError(f"a study named {study.name!r} is registered already")
    for other in _STUDIES.values():
        if (
            study.format is not None
            and other.format == study.format
            and other.from_document is not study.from_document
        ):
            raise ValueError(
                f"study {study.name!r}: the format {study.format!r} of study {other.name!r} "
                "has another reader"
            )
    _STUDIES[study.name] = study
    return study


def unregister(name: str) -> None:
    """Remove a study (for tests that register their own)."""
    _STUDIES.pop(name, None)


def rooms() -> list[str]:
    """The rooms of the built-in studies: the subpackages of ``bogie.studies`` that have a
    ``study`` module (found, not imported), by name."""
    package = importlib.import_module(__package__ or "bogie.studies")
    found = []
    for info in pkgutil.iter_modules(package.__path__):
        inside = [os.path.join(path, info.name) for path in package.__path__]
        if info.ispkg and any(m.name == DECLARATION for m in pkgutil.iter_modules(inside)):
            found.append(info.name)
    return sorted(found)


def studies() -> dict[str, Study]:
    """Every registered study by name: the built-in ones first, then the plugins' (each in
    the order of its ``rank``)."""
    global _loaded
    if not _loaded:
        _loaded = True
        for name in rooms():
            module = importlib.import_module(f"{__package__}.{name}.{DECLARATION}")
            _ROOMS[module.STUDY.name] = name
        for module_name in filter(None, os.environ.get(PLUGINS, "").split(",")):
            try:
                importlib.import_module(module_name.strip())
            except ImportError as exc:
                raise InputError(f"{PLUGINS}: cannot import {module_name!r}: {exc}") from exc
    listed = sorted(_STUDIES.values(), key=lambda s: (s.name not in _ROOMS, s.rank))
    return {study.name: study for study in listed}


def room(study: Study) -> str | None:
    """The room of a built-in study (its package ``bogie.studies.<room>``); None for a
    plugin's."""
    studies()
    return _ROOMS.get(study.name)


def readers() -> dict[str, Callable[[Record], Any]]:
    """The reader of each document format the studies declare, by format."""
    return {s.format: s.from_document for s in studies().values() if s.format is not None}


def read(document: Record) -> Any:
    """The core's result object of a study's document (its ``format``'s reader, e.g.
    ``SweepResult.from_dict`` for a ``bogie.sweep`` document); a document of a format no study
    declares as it is."""
    return readers().get(str(document.get("format")), same_document)(document)


def get(name: str) -> Study:
    found = studies()
    if name not in found:
        raise InputError(f"unknown study {name!r}; known: {', '.join(found)}")
    return found[name]
