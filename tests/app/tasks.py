"""Module-level task functions for the worker-pool tests (workers import them by name)."""

from __future__ import annotations

import os
import time
from collections.abc import Iterator


def count(n: int, delay: float = 0.0) -> Iterator[int]:
    for k in range(n):
        if delay:
            time.sleep(delay)
        yield k


def pid_after(delay: float) -> Iterator[int]:
    yield os.getpid()
    time.sleep(delay)
    yield os.getpid()


def fail_after(n: int) -> Iterator[int]:
    yield from range(n)
    raise ValueError(f"failed after {n}")


def die() -> Iterator[int]:
    yield 1
    os._exit(3)


def wait_for_file(path: str) -> Iterator[float]:
    """(A warm-up task) done once ``path`` exists."""
    while not os.path.exists(path):
        time.sleep(0.01)
    yield 0.0


def spin(cpu_seconds: float) -> Iterator[float]:
    """Busy for ``cpu_seconds`` of this process's CPU time, then its total CPU time."""
    began = time.process_time()
    yield began
    while time.process_time() - began < cpu_seconds:
        pass
    yield time.process_time()
