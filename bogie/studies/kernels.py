"""The compiled kernels the studies run on, compiled (or loaded from numba's cache) ahead of
the first study: a process that calls ``compile_kernels`` for every group of ``KERNEL_GROUPS``
then runs any study of the registry without compiling (``tests/bogie/test_kernels.py``).

Numba compiles a kernel on its first call and keeps it in its on-disk cache (beside the
sources, or in ``NUMBA_CACHE_DIR``); on an empty cache that is some 15-20 s of one core (the
integrator four fifths of it), later a load of a fraction of a second. The groups are
independent: run in separate processes, each compiles what it needs into the shared cache.

    >>> for group in KERNEL_GROUPS:
    ...     compile_kernels(group)
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import numpy as np

from bogie.dynamics import periods
from bogie.dynamics.executors import Task
from bogie.errors import InputError
from bogie.model import BOGIE, presets, state
from bogie.studies.simulate import simulate


def _integrator() -> None:
    # The integrator (one specialisation serves every system: it is typed by the functions'
    # signature), with the bogie's vector field and switching functions; and the classifier's
    # period search, which every study that integrates calls.
    simulate(presets.get("reference"), 100.0, state(yw1=0.012), 0.01, sample_rate=1000.0)
    points, labels = np.zeros((4, 2)), np.array([1, 2, 1, 2], dtype=np.int64)
    periods.joint_period(points, labels, 2, 2, 1e-3, 2.0)
    periods.period(points, 2, 2, 1e-3, 2.0)


def _jacobian() -> None:
    # The analytic Jacobian and the call that evaluates a system function from Python.
    y, p = state(yw1=0.001), presets.get("reference").to_vector(100.0)
    BOGIE.evaluate(y, p)
    BOGIE.evaluate_jacobian(y, p)


def _variational() -> None:
    # The variational equations (Lyapunov exponents, monodromy matrices), and the switching
    # functions along a trajectory.
    p = presets.get("reference").to_vector(100.0)
    BOGIE.variational.compiled  # noqa: B018  (compiles it)
    BOGIE.evaluate_switches_along(np.zeros((1, BOGIE.dimension)), p)


_GROUPS: dict[str, Callable[[], None]] = {
    "integrator": _integrator,
    "jacobian": _jacobian,
    "variational": _variational,
}
KERNEL_GROUPS: tuple[str, ...] = tuple(_GROUPS)  # the integrator first: every study needs it


def compile_kernels(group: str) -> Iterator[float]:
    """Compile (or load) the kernels of ``group``, one of ``KERNEL_GROUPS``; yields the
    seconds it took, once (a generator: it runs as a task of an executor)."""
    if group not in _GROUPS:
        raise InputError(f"unknown kernel group {group!r}; known: {', '.join(KERNEL_GROUPS)}")
    started = time.perf_counter()
    _GROUPS[group]()
    yield time.perf_counter() - started


def warm_up_tasks() -> tuple[list[Task], list[Task]]:
    """One task a group, for an executor's workers to run at start (``app.jobs.pool``): the
    integrator's, which every study needs (jobs wait for it), and the others' (run while
    workers are idle; a job that needs them sooner compiles them itself)."""
    tasks = [Task(compile_kernels, (group,)) for group in KERNEL_GROUPS]
    return tasks[:1], tasks[1:]


def main() -> None:
    """``python -m bogie.studies.kernels``: compile (or load) every group, say how long each
    took (the image's build does it, so that a container starts warm)."""
    for group in KERNEL_GROUPS:
        print(f"{group}: {sum(compile_kernels(group)):.2f} s")


if __name__ == "__main__":
    main()
