"""The suite's tiers, the tests that run one at a time, and the numba kernels compiled once a
run, before the tests.

The unit tier (``./scripts/test -m unit``, under a minute) is the tests of the modules in
``UNIT_MODULES`` that are not slow: the core and the service's parts in process, with no worker
processes, servers, subprocesses or browsers. The marker is given here, not in the modules.

Before the tests, this process compiles (or loads from numba's cache) every kernel group of
``bogie.studies.kernels`` and the test systems (``tests/bogie/systems.py``, compiled at import),
so that the processes the tests start, pytest-xdist's workers among them, load them from the
cache instead of compiling them each (some 30 s of a core on an empty cache)."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

TESTS = Path(__file__).parent
UNIT_MODULES = frozenset(
    {
        "app/test_events.py",
        "app/test_hub.py",
        "app/test_jobs_validation.py",
        "app/test_lifecycle.py",
        "app/test_presets.py",
        "app/test_request_walk.py",
        "app/test_resume.py",
        "app/test_retention.py",
        "app/test_security.py",
        "app/test_store.py",
        "bogie/test_analyze.py",
        "bogie/test_branch_from_speed.py",
        "bogie/test_branches.py",
        "bogie/test_branching.py",
        "bogie/test_classify.py",
        "bogie/test_periods.py",
        "bogie/test_cycle_check.py",
        "bogie/test_equilibria.py",
        "bogie/test_figures.py",
        "bogie/test_generated_sources.py",
        "bogie/test_integrator.py",
        "bogie/test_lyapunov.py",
        "bogie/test_model.py",
        "bogie/test_motion_targets.py",
        "bogie/test_option_defaults.py",
        "bogie/test_params.py",
        "bogie/test_periodic.py",
        "bogie/test_point_curves.py",
        "bogie/test_presets.py",
        "bogie/test_simulate.py",
        "bogie/test_spectra.py",
        "bogie/test_system_conformance.py",
        "bogie/test_tableaux.py",
        "test_docs.py",
        "test_formats.py",
        "test_notebooks.py",
    }
)
# Under pytest-xdist (scripts/test: --dist loadgroup) these run on one worker, one at a time:
# each starts a server and a browser, or measures latencies under load, and two at once would
# share the two cores of CI between two servers.
ONE_AT_A_TIME = ("frontend/", "app/test_load.py")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "unit: the fast in-process tier (tests/conftest.py)")
    missing = sorted(name for name in UNIT_MODULES if not (TESTS / name).is_file())
    if missing:
        raise pytest.UsageError(f"tests/conftest.py's UNIT_MODULES has no such file: {missing}")


def pytest_sessionstart(session: pytest.Session) -> None:
    if hasattr(session.config, "workerinput"):
        return  # a pytest-xdist worker: its controller compiled them
    from bogie.studies.kernels import KERNEL_GROUPS, compile_kernels

    for group in KERNEL_GROUPS:
        for _ in compile_kernels(group):
            pass
    importlib.import_module("tests.bogie.systems")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        path = item.path.relative_to(TESTS).as_posix()
        if path in UNIT_MODULES and item.get_closest_marker("slow") is None:
            item.add_marker(pytest.mark.unit)
        if path.startswith(ONE_AT_A_TIME):
            item.add_marker(pytest.mark.xdist_group("one-at-a-time"))
