"""Where sweep chunks run: a small executor interface, in process or on worker processes.

An executor runs :class:`Task`s, each a picklable module-level function returning an iterable,
and streams ``(task index, item)`` pairs as the items are produced, from all tasks at once.
Closing the stream cancels what is left: workers stop before their next item. Another backend
(Dask, later) implements the same two methods; the sweep code does not change.
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Protocol

from bogie.errors import InputError


class Cancelled(Exception):  # an outcome, not an error
    """A stream's ``stop`` event was set (executors that take one): its tasks were stopped."""


@dataclass(frozen=True)
class Task:
    """``function(*args)``, an iterable of items; both must pickle for process executors."""

    function: Callable[..., Iterable[Any]]
    args: tuple[Any, ...] = field(default_factory=tuple)


def task_items(messages: Iterable[tuple[int, str, Any]], tasks: int) -> Iterator[tuple[int, Any]]:
    """``(task index, item)`` from the messages of running tasks (``(index, "item", item)``,
    ``(index, "done", None)``, ``(index, "error", exception)``) until all ``tasks`` are done;
    a task's error is raised here."""
    finished = 0
    if tasks == 0:
        return
    for index, kind, payload in messages:
        if kind == "item":
            yield index, payload
        elif kind == "done":
            finished += 1
            if finished == tasks:
                return
        else:
            raise payload


class Executor(Protocol):
    """Runs tasks and streams their items."""

    @property
    def workers(self) -> int: ...

    def stream(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        """Yield ``(index of the task in tasks, item)`` as produced; items of one task come in
        order. Closing the iterator cancels the remaining work."""
        ...

    def close(self) -> None: ...


class SerialExecutor:
    """Runs the tasks one after the other in this process (the reference behaviour)."""

    workers = 1

    def stream(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        for index, task in enumerate(tasks):
            for item in task.function(*task.args):
                yield index, item

    def close(self) -> None:
        return None


# Worker-process globals, set by the pool initialiser.
_RESULTS: Any = None
_CANCELLED: Any = None


# How often a worker looks whether the process that started it is still there [s].
PARENT_CHECK_S = 1.0


def _initialise_worker(results: Any, cancelled: Any) -> None:
    global _RESULTS, _CANCELLED
    _RESULTS, _CANCELLED = results, cancelled
    parent = os.getppid()

    def watch() -> None:  # a task of a killed CLI or script must not run on without it
        while os.getppid() == parent:
            time.sleep(PARENT_CHECK_S)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _run_in_worker(
    run: int, index: int, function: Callable[..., Iterable[Any]], args: tuple[Any, ...]
) -> None:
    try:
        for item in function(*args):
            if _CANCELLED.value >= run:
                break
            _RESULTS.put((run, index, "item", item))
        _RESULTS.put((run, index, "done", None))
    except BaseException as exc:  # report everything, the stream re-raises it
        try:
            _RESULTS.put((run, index, "error", exc))
        except Exception:  # the exception itself does not pickle
            _RESULTS.put((run, index, "error", RuntimeError(repr(exc))))


def _raise_failed(futures: list[Future[None]]) -> None:
    for future in futures:
        error = future.exception() if future.done() and not future.cancelled() else None
        if error is not None:
            raise error


class ProcessExecutor:
    """A persistent pool of worker processes (started with ``spawn``: safe with numba and
    threads). One stream at a time; cancelling a stream leaves the workers idle and ready."""

    def __init__(self, workers: int | None = None) -> None:
        count = workers if workers is not None else (os.cpu_count() or 1)
        if count < 1:
            raise InputError(f"workers must be >= 1; got {count}")
        self._workers = count
        context = multiprocessing.get_context("spawn")
        self._results: Any = context.Queue()
        self._cancelled: Any = context.Value("q", 0)
        self._pool = ProcessPoolExecutor(
            max_workers=count,
            mp_context=context,
            initializer=_initialise_worker,
            initargs=(self._results, self._cancelled),
        )
        self._run = 0

    @property
    def workers(self) -> int:
        return self._workers

    def stream(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        self._run += 1
        run = self._run
        futures: list[Future[None]] = [
            self._pool.submit(_run_in_worker, run, index, task.function, task.args)
            for index, task in enumerate(tasks)
        ]
        completed = False

        def messages() -> Iterator[tuple[int, str, Any]]:
            while True:
                try:
                    message_run, index, kind, payload = self._results.get(timeout=0.2)
                except queue.Empty:
                    _raise_failed(futures)  # a worker process that died reports here
                    continue
                if message_run == run:  # (not one left over from a cancelled stream)
                    yield index, kind, payload

        try:
            yield from task_items(messages(), len(futures))
            completed = True
        finally:
            if not completed:
                self._cancelled.value = run
                for future in futures:
                    future.cancel()
                for future in futures:
                    if not future.cancelled():
                        future.exception()  # wait: it stops before its next item

    def close(self) -> None:
        self._cancelled.value = self._run
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> ProcessExecutor:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
