"""The notebooks of examples/ (scripts/run_notebooks.py runs them and writes their outputs):
each is committed with the outputs of its code, every code cell run once, in order, none
failed (read here, in the unit tier); and each runs again in a temporary copy, in a kernel of
its own (nbclient), without an error and with outputs of the kinds committed: the client's
against a server the test starts, its URL in BOGIE_URL (slow: a server, kernels)."""

from __future__ import annotations

import importlib.util
import json
import shutil
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from bogie.client import Client
from tests.app.live import LiveServer

ROOT = Path(__file__).resolve().parents[1]


def run_notebooks() -> ModuleType:
    """scripts/run_notebooks.py, imported without running it (its heavy imports are lazy)."""
    spec = importlib.util.spec_from_file_location(
        "run_notebooks", ROOT / "scripts/run_notebooks.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


SCRIPT = run_notebooks()


def committed(name: str) -> dict[str, Any]:
    notebook: dict[str, Any] = json.loads((SCRIPT.EXAMPLES / name).read_text(encoding="utf-8"))
    return notebook


def kinds(notebook: dict[str, Any]) -> list[list[str]]:
    """Each code cell's outputs by kind: a stream's name, a result's or display's formats."""

    def kind(output: dict[str, Any]) -> str:
        if output["output_type"] == "stream":
            return str(output["name"])
        return ", ".join(sorted(output.get("data", {}))) or output["output_type"]

    cells = [cell for cell in notebook["cells"] if cell["cell_type"] == "code"]
    return [[kind(output) for output in cell["outputs"]] for cell in cells]


def test_the_examples_folder_holds_the_notebooks_the_script_runs() -> None:
    assert sorted(p.name for p in SCRIPT.EXAMPLES.glob("*.ipynb")) == sorted(SCRIPT.NOTEBOOKS)


@pytest.mark.parametrize("name", list(SCRIPT.NOTEBOOKS))
def test_a_committed_notebook_carries_the_outputs_of_its_code(name: str) -> None:
    notebook = committed(name)
    assert SCRIPT.stale(notebook) == [], "run scripts/run_notebooks.py"
    assert any(kinds(notebook)), "no output at all"
    assert notebook["metadata"]["kernelspec"]["name"] == "python3"


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SCRIPT.NOTEBOOKS))
def test_a_notebook_runs_in_a_kernel_of_its_own(name: str, tmp_path: Path) -> None:
    copy = tmp_path / name
    shutil.copyfile(SCRIPT.EXAMPLES / name, copy)
    server = LiveServer(tmp_path / "jobs.sqlite").start() if SCRIPT.NOTEBOOKS[name] else None
    try:
        env = {"BOGIE_URL": server.url} if server is not None else {}
        notebook = SCRIPT.execute(copy, env, tmp_path)  # CellExecutionError where a cell fails
        assert SCRIPT.stale(notebook) == []
        assert kinds(notebook) == kinds(committed(name))
        if server is not None:  # it used the server at BOGIE_URL
            with Client(server.url) as client:
                jobs = {job.kind: job for job in client.jobs()}
                assert sorted(jobs) == ["analysis", "sweep"]
                assert all(job.status == "succeeded" for job in jobs.values())
                assert jobs["sweep"].info["records"] == 62
    finally:
        if server is not None:
            server.stop()
