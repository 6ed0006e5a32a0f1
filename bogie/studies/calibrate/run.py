"""The fit itself (:func:`calibrate`): the start, the global search where asked, the least
squares, each evaluation yielded as it is made and the result last."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np

from bogie.dynamics.executors import Executor, SerialExecutor, Task
from bogie.dynamics.fitting import FitResult, SearchResult, Trial, global_search, least_squares_fit
from bogie.errors import BogieError, InputError
from bogie.studies.calibrate.options import CalibrationOptions
from bogie.studies.calibrate.problem import Problem, evaluate, evaluate_staged
from bogie.studies.calibrate.quantities import UnreachableError
from bogie.studies.calibrate.result import Calibration, Evaluation, _calibration

# Each residual of a start the model cannot be evaluated at (allowed where a search comes
# first): far above any computed one, so that every evaluated candidate ranks before it.
UNREACHED_RESIDUAL = 1e3


def calibrate(
    options: CalibrationOptions,
    *,
    executor: Executor | None = None,
    step: float = 1e-4,
    resume: Sequence[Mapping[str, Any]] = (),
) -> Iterator[Evaluation | Calibration]:
    """Fit the options' ``unknowns`` (starting from their values in the options' bogie: the
    options' rules tie the unknowns' bounds to it) so that the model with its other
    parameters reproduces the ``targets`` in the least-squares sense, searching the speeds
    ``[v_min, v_max]``. Yields every :class:`Evaluation` as it is made, then the
    :class:`Calibration`. ``resume``: evaluation records (``as_dict``) of an earlier run of
    the same request, taken instead of computed again. ``max_evaluations`` bounds the
    optimiser's; the central differences at the answer come on top (two per unknown).
    ``search``: a global stage first (:class:`SearchSpec`; its evaluations' purpose
    "search"), the least squares starting from its best candidate. ``step``: the finite
    differences' step in the scaled unknowns.

    Raises :class:`InputError` where the model cannot be evaluated: a target it cannot reach
    from the start (before anything is yielded) unless a search comes first; then the start
    is an evaluation that failed, and the error comes only if every candidate failed too.
    (A bad request is refused by the options.)"""
    problem = _problem(options)
    search, n = options.search, len(problem.unknowns)
    u_base = problem.u_base
    stored = [r for r in resume if r.get("type") == "evaluation"]
    known = {tuple(r["u"]): _trial(r) for r in stored if r["purpose"] != "search"}
    index = 0
    made_start = u_base not in known
    if made_start:
        try:
            known[u_base] = _start(problem, executor)
        except InputError as exc:
            if search is None:
                raise
            # A search may start where the model has no answer (its best candidate will).
            residuals = (UNREACHED_RESIDUAL,) * _residual_count(problem)
            known[u_base] = Trial(u_base, residuals, None, "start", str(exc))
        yield _evaluation(problem, known[u_base], index)
        index += 1
    failure_residual = 10.0 * max(1.0, *(abs(r) for r in known[u_base].residuals))
    u_first = u_base
    if search is not None:
        searched = {tuple(r["u"]): _trial(r) for r in stored if r["purpose"] == "search"}
        candidates = global_search(
            (evaluate_staged, (problem, search.stage)),
            u_base,
            [0.0] * n,
            [1.0] * n,
            executor=executor,
            population=search.population,
            generations=search.generations,
            seed=search.seed,
            failure_residual=failure_residual,
            known=searched,
        )
        for candidate in candidates:
            if isinstance(candidate, SearchResult):
                u_first = candidate.u
                break
            yield _evaluation(problem, candidate, index)
            index += 1
    if u_first in known and known[u_first].failure is not None:
        raise InputError(
            f"the model cannot be evaluated at any candidate of the search, nor at "
            f"the start ({known[u_first].failure})"
        )
    fit = least_squares_fit(
        (evaluate, (problem,)),
        u_first,
        [0.0] * n,
        [1.0] * n,
        executor=executor,
        max_evaluations=options.max_evaluations,
        step=step,
        tolerance=options.tolerance,
        failure_residual=failure_residual,
        known=known,
    )
    settings = {
        "v_min": options.v_min,
        "v_max": options.v_max,
        "prior": options.prior,
        "step": step,
        "max_evaluations": options.max_evaluations,
        "tolerance": options.tolerance,
        **({} if search is None else {"search": search.model_dump()}),
    }
    for item in fit:
        if isinstance(item, FitResult):
            yield _calibration(problem, item, settings)
            return
        if made_start and item.u == u_base and u_first == u_base:
            continue  # the start, made (and yielded) above
        yield _evaluation(problem, item, index)
        index += 1


def _problem(options: CalibrationOptions) -> Problem:
    params = options.params.build()
    unknowns = tuple(u.build() for u in options.unknowns)
    targets = tuple(t.build() for t in options.targets)
    u_base = tuple(u.to_u(getattr(params, u.name)) for u in unknowns)
    v_min, v_max = options.v_min, options.v_max
    return Problem(params, unknowns, targets, v_min, v_max, options.prior, u_base)


def _residual_count(problem: Problem) -> int:
    return len(problem.targets) + (len(problem.unknowns) if problem.prior else 0)


def _start(problem: Problem, executor: Executor | None) -> Trial:
    """The evaluation at the base values, or the InputError saying why there is none."""
    stream = (executor or SerialExecutor()).stream([Task(_start_task, (problem,))])
    try:
        (_, (outcome, *details)), *_ = list(stream)
    finally:
        getattr(stream, "close", lambda: None)()
    if outcome == "unreachable":
        quantity, reason = details
        raise InputError(f"the target {quantity} cannot be computed from the start: {reason}")
    if outcome == "failed":
        raise InputError(f"the model cannot be evaluated at the start: {details[0]}")
    residuals, payload = details
    return Trial(problem.u_base, tuple(residuals), payload, "start")


def _start_task(problem: Problem) -> Iterator[tuple[Any, ...]]:
    """In a worker: the start's evaluation, or why there is none."""
    try:
        yield ("done", *evaluate(problem, np.asarray(problem.u_base)))
    except UnreachableError as exc:
        yield "unreachable", exc.quantity, exc.reason
    except BogieError as exc:
        yield "failed", str(exc)


def _trial(record: Mapping[str, Any]) -> Trial:
    payload = {"values": record["values"], "quantities": record["quantities"]}
    return Trial(
        tuple(record["u"]),
        tuple(record["vector"]),
        payload,
        record["purpose"],
        record.get("failure"),
    )


def _evaluation(problem: Problem, trial: Trial, index: int) -> Evaluation:
    payload = trial.payload or {"values": problem.values(trial.u), "quantities": {}}
    residuals = None
    if trial.failure is None:
        keys = [t.key for t in problem.targets]
        residuals = dict(zip(keys, trial.residuals[: len(keys)], strict=True))
    return Evaluation(
        index,
        trial.purpose,
        trial.u,
        payload["values"],
        payload["quantities"],
        residuals,
        trial.residuals,
        trial.failure,
        trial.stored,
    )
