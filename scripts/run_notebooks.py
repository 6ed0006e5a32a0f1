"""Run the notebooks of examples/ and write them back with their outputs (they are committed
with them):

    .venv/bin/python scripts/run_notebooks.py                 # every notebook of NOTEBOOKS
    .venv/bin/python scripts/run_notebooks.py client.ipynb    # one of them
    .venv/bin/python scripts/run_notebooks.py --check         # exit 1 where one is not current

Each runs in a fresh kernel (nbclient, ipykernel) in examples/, as Jupyter runs it there; the
client's notebook against a service this script starts on a free loopback port (its jobs in a
temporary file, its URL in ``BOGIE_URL``, which the notebook reads; without it the notebook
uses the README's service). The figures are kept as data (``PLOTLY_RENDERER``: JupyterLab and
VS Code draw them), not with plotly.js inlined, some 4.6 MB a notebook. A notebook written here
keeps the digest of the code it ran in its metadata (``bogie-lab``): ``--check`` and
tests/test_notebooks.py compare it with its code, and the slow test there runs both again.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
# The notebooks, each with whether it needs a running service (its URL in BOGIE_URL).
NOTEBOOKS = {"client.ipynb": True, "resultant-diagram.ipynb": False}
METADATA = "bogie-lab"  # the notebook's metadata entry this script writes
RENDERER = "plotly_mimetype"
TIMEOUT = 300  # [s] the longest a cell may run


def code_digest(notebook: Mapping[str, Any]) -> str:
    """The sha256 of the notebook's code cells, in order."""
    sources = [
        "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
        for cell in notebook["cells"]
        if cell["cell_type"] == "code"
    ]
    return hashlib.sha256(json.dumps(sources).encode()).hexdigest()


def local_paths() -> list[str]:
    """The folders of this machine that no committed output may name."""
    return [str(ROOT), str(Path.home()), tempfile.gettempdir()]


def stale(notebook: Mapping[str, Any]) -> list[str]:
    """Why the notebook's outputs are not those of its code, run once here; empty when they
    are: every code cell run once, in order, none failed; the code that ran (the digest in
    its metadata) is its code; no output names a folder of this machine."""
    cells = [cell for cell in notebook["cells"] if cell["cell_type"] == "code"]
    problems = []
    counts = [cell.get("execution_count") for cell in cells]
    if counts != list(range(1, len(cells) + 1)):
        problems.append(f"its code cells did not run once each, in order: {counts}")
    ran = notebook.get("metadata", {}).get(METADATA, {}).get("code_sha256")
    if ran != code_digest(notebook):
        problems.append("its code is not the code its outputs came from")
    for number, cell in enumerate(cells):
        for output in cell.get("outputs", []):
            if output["output_type"] == "error":
                problems.append(f"code cell {number} failed: {output['ename']}")
            text = json.dumps(output)
            problems += [
                f"code cell {number} names {path}" for path in local_paths() if path in text
            ]
    return problems


def execute(path: Path, env: Mapping[str, str], folder: Path) -> Any:
    """The notebook at ``path`` run in a fresh kernel working in ``folder``, with ``env`` added
    to this process's environment, its digest in its metadata; nbclient's CellExecutionError
    where a cell fails."""
    import nbformat
    from nbclient import NotebookClient

    notebook = nbformat.read(path, as_version=4)
    client = NotebookClient(
        notebook,
        timeout=TIMEOUT,
        kernel_name="python3",
        record_timing=False,
        coalesce_streams=True,
        resources={"metadata": {"path": str(folder)}},
    )
    client.execute(env={**os.environ, "PLOTLY_RENDERER": RENDERER, **env})
    notebook.metadata[METADATA] = {"code_sha256": code_digest(notebook)}
    return notebook


@contextmanager
def service() -> Iterator[str]:
    """A service of its own (``bogie-lab serve`` on a free loopback port, two workers, its
    jobs in a temporary file), stopped at the end; its URL."""
    import httpx2

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    url = f"http://127.0.0.1:{port}"
    with tempfile.TemporaryDirectory() as folder:
        options = ["--port", str(port), "--database", f"{folder}/jobs.sqlite", "--workers", "2"]
        server = subprocess.Popen(
            [sys.executable, "-m", "app.server", "serve", *options],
            cwd=ROOT,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            deadline = time.monotonic() + 120
            while True:
                if server.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"the service did not start at {url}")
                try:
                    if httpx2.get(f"{url}/api/v1/health", timeout=1).status_code == 200:
                        break
                except httpx2.TransportError:
                    time.sleep(0.2)
            yield url
        finally:
            server.terminate()
            server.wait(30)


def run(name: str) -> Any:
    """The notebook ``name`` of examples/ run (against a service of its own if it needs one)."""
    path = EXAMPLES / name
    if not NOTEBOOKS[name]:
        return execute(path, {}, EXAMPLES)
    with service() as url:
        return execute(path, {"BOGIE_URL": url}, EXAMPLES)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help=f"notebooks of examples/ (all: {list(NOTEBOOKS)})")
    parser.add_argument("--check", action="store_true", help="exit 1 where one is not current")
    args = parser.parse_args(argv)
    names = args.names or list(NOTEBOOKS)
    unknown = sorted(set(names) - set(NOTEBOOKS))
    if unknown:
        parser.error(f"no such notebook: {unknown}; known: {list(NOTEBOOKS)}")
    if args.check:
        found = {n: stale(json.loads((EXAMPLES / n).read_text(encoding="utf-8"))) for n in names}
        for name, problems in found.items():
            for problem in problems:
                print(f"examples/{name}: {problem} (run scripts/run_notebooks.py)")
        return 1 if any(found.values()) else 0
    import nbformat

    for name in names:
        started = time.monotonic()
        notebook = run(name)
        seconds = time.monotonic() - started
        problems = stale(notebook)
        if problems:
            print(f"examples/{name}: not written: {'; '.join(problems)}")
            return 1
        nbformat.write(notebook, EXAMPLES / name)
        print(f"examples/{name}: run in {seconds:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
