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
from typing import Any, Protocol

from bogie.dynamics.executors import Executor, Task
from bogie.dynamics.tableaux import PAIRS
from bogie.errors import InputError
from bogie.studies.options import CHECK_ATOL, CHECK_RTOL, Integration, StudyOptions

Record = dict[str, Any]
# The built-in studies, imported when the registry is first read (each registers itself).
BUILTIN = ("simulate", "sweep", "analyze", "lyapunov", "stationary", "continuation", "calibration")
# More studies: modules named in this variable (comma-separated) are imported after them, in
# every process that reads the registry (the service's workers too).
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


class CostModel(Protocol):
    """A study's ``cost(options, workers)``: what it costs on an executor of ``workers``."""

    def __call__(self, options: Any, workers: int = 1) -> Cost: ...


# What the work costs. Every constant here was measured with bench/bench_cost.py and probes of
# the same requests (the CPU time of the process, on this project's 2-core machines shared
# with other builds, 22 December 2026 from 01:40 UTC, both presets, stationary and hunting
# motion), and checked in its run at 02:25 UTC (its baseline 0.92 to 1.06: as quiet as the
# calibration's), where 593 of its 631 requests took 0.5 to 2 times their estimate.

# The integrator's defaults, at which cpu_seconds_per_second was fitted.
_DEFAULT = Integration.model_fields
STATE_SCALE = 1e-2  # [m] the wheelsets' lateral motion, against which atol weighs beside rtol
# CPU time of a pair against DOP853's at the default tolerances where the error bounds the
# steps (from 50 m/s on): DOPRI5's steps are cheaper (7 stages to 12) but more, 1.7 to 2.1
# times DOP853's time there; in the stiff part (about 1/V), whose steps stability bounds,
# both take the same time (1.0 to 1.1 times, 1 to 20 m/s).
METHOD_COST = {"DOP853": 1.0, "DOP5": 1.85}
# The share of an integration's CPU time that does not scale with the tolerance (the located
# flange kinks, the steps stability bounds at low speed): from rtol 1e-8 to 1e-6 DOP853 took
# 0.75 times the time (0.56 for the steps alone), to 1e-10 1.64 times (1.78), DOPRI5 to 1e-6
# 0.56 times (0.40).
FIXED_SHARE = 0.3
# The hunting motion costs more than the stationary one: some 1.6 ms a simulated second from
# about the presets' critical speeds (85 and 89 m/s) on, 0.2 to 0.4 ms below.
HUNTING_SPEED = 90.0  # [m/s]
VALUE_CPU = 1.3e-7  # [s] one value of sampled output: 0.12 us (14 components), 0.15 us (4)
RENORMALISATION_CPU = 3.5e-4  # [s] one Lyapunov interval's restart and QR: 0.28 to 0.51 ms
# A tangent vector's share: a Lyapunov run with k vectors costs (TANGENT_BASE + k *
# TANGENT_PER_VECTOR) times the trajectory alone (3.4 for one vector, 4.7 for six).
TANGENT_BASE, TANGENT_PER_VECTOR = 3.2, 0.25
VALUE_BYTES = 27  # JSON of one stored value: 23 (a simulation's samples) to 28 (an analysis')
# The hunting wavelength of the bogie (its cycles' period is about this over the speed).
HUNTING_WAVELENGTH = 30.0  # [m]: 0.36 s at 85 m/s (reference), 0.38 s at 89 m/s (gao2012)
STATIONARY_POINT_CPU = 1.4e-4  # [s] a point of the root locus: 0.13 to 0.15 ms
HOPF_CPU = 0.05  # [s] the Hopf point and its type: 0.04 to 0.06 s
# A point of a branch of cycles (the Newton iterations on the half-period map, with the
# sensitivities): the geometric mean of the default continuation's 9 ms a point on gao2012
# (490 points, no period doubling) and 33 ms on the reference preset (its switch to the
# doubled cycles at a period doubling takes some 12 to 15 s of its 600 points' 20 s).
CYCLE_POINT_CPU = 17.5e-3  # [s]
# A sweep's refinement: the changes of classification it locates per direction (4.2 to 4.6
# on the reference preset, 2.5 on gao2012 from 60 to 130 m/s), each a bisection; a refined
# speed costs REFINED_SPEED_COST times a grid speed's (where the motion changes it is often
# irregular, its recording extended: 2.1 to 4.3).
REFINED_CHANGES, REFINED_SPEED_COST = 3.5, 3.0
# The values of a sweep record besides its section points (the final state, the amplitudes,
# the classification, the statistics): some 1.2 kB of JSON.
SWEEP_RECORD_VALUES = 45


def tolerance_factor(integrator: Integration) -> float:
    """The CPU time of an integration at the ``integrator``'s tolerances over its time at the
    defaults (rtol 1e-8, atol 1e-12): the steps grow like tol^(-1/(q+1)) for the method's
    error estimate of order q (the step-size controller's rule), tol = rtol + atol /
    STATE_SCALE, but for a FIXED_SHARE."""
    order = PAIRS[integrator.method.upper()].error_order
    tolerance = integrator.rtol + integrator.atol / STATE_SCALE
    default = _DEFAULT["rtol"].default + _DEFAULT["atol"].default / STATE_SCALE
    steps = (tolerance / default) ** (-1.0 / (order + 1))
    return FIXED_SHARE + (1 - FIXED_SHARE) * steps


def cpu_seconds_per_second(speed: float, integrator: Integration | None = None) -> float:
    """Estimated CPU seconds one simulated second of the bogie costs at ``speed`` [m/s], with
    the ``integrator``'s method and tolerances (None: the defaults): the creep forces (about
    1/V) make the motion stiff at low speed, the hunting motion from about HUNTING_SPEED on
    costs a plateau. Fitted (minimax in the log) at the defaults to measurements from 1 to
    300 m/s, both presets, stationary and hunting motion: 0.45 to 2.3 times it, 0.5 to 1.8
    but at 80 m/s, where one preset is stationary from a small disturbance and hunts from a
    large one (0.3 and 1.4 ms a second): no formula in V alone comes closer."""
    method, tolerance = 1.0, 1.0
    if integrator is not None:
        method = METHOD_COST[PAIRS[integrator.method.upper()].name]
        tolerance = tolerance_factor(integrator)
    hunting = 1.6e-3 / (1 + (HUNTING_SPEED / speed) ** 6)
    return tolerance * (6.5e-3 / speed + method * (5e-5 + hunting))


def integration_cpu_seconds(
    speed: float, seconds: float, integrator: Integration | None = None, values: float = 0.0
) -> float:
    """Estimated CPU seconds of ``seconds`` simulated at ``speed`` [m/s], with ``values`` of
    sampled output."""
    return seconds * cpu_seconds_per_second(speed, integrator) + values * VALUE_CPU


def lyapunov_cpu_seconds(
    speed: float,
    integrator: Integration,
    count: int,
    duration: float,
    interval: float,
    check: bool,
) -> float:
    """Estimated CPU seconds of ``count`` Lyapunov exponents over ``duration`` seconds,
    re-orthonormalised every ``interval`` (each a restart of the integration), and with
    ``check`` the two trajectories as well (at their tighter tolerances, both restarted at
    every interval)."""
    tangent = TANGENT_BASE + TANGENT_PER_VECTOR * count
    cpu = integration_cpu_seconds(speed, tangent * duration, integrator)
    cpu += duration / interval * RENORMALISATION_CPU
    if check:
        tolerances = {
            "rtol": min(integrator.rtol, CHECK_RTOL),
            "atol": min(integrator.atol, CHECK_ATOL),
        }
        cpu += 2 * integration_cpu_seconds(
            speed, duration, integrator.model_copy(update=tolerances)
        )
        cpu += 2 * duration / interval * RENORMALISATION_CPU
    return cpu


def crossings_per_second(speed: float) -> float:
    """The section crossings (Sigma1 and Sigma2 together) one simulated second has at ``speed``
    [m/s]: two a hunting period, stationary motion too (its decaying oscillation); measured 3.5
    to 7 a second from 60 to 130 m/s."""
    return 2.0 * speed / HUNTING_WAVELENGTH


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
    record by record, where it lists its records (None: it is assembled whole)."""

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
    unit: str = "records"  # what progress counts
    counts: Callable[[Record], bool] = lambda record: True  # whether a record is progress
    format: str | None = None
    from_document: Callable[[Record], Any] = same_document
    listed: ListedRecords | None = None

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
