"""The page's pure modules (no DOM: the views, the view in the address) pass their own tests
under Node's test runner (``tests/frontend/js``; Debian's ``nodejs``, which ``.ci/run``
installs), in the fast suite, without a browser."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TESTS = ROOT / "tests" / "frontend" / "js"
# The page's modules are ES modules named .js, as the browser loads them.
NODE = ["--test", "--experimental-default-type=module"]


def test_the_page_s_pure_modules_pass_their_node_tests() -> None:
    node = shutil.which("node")
    assert node is not None, "Node.js runs these tests: apt-get install -y nodejs"
    files = sorted(str(p) for p in TESTS.glob("*.test.js"))
    assert len(files) >= 2
    run = subprocess.run([node, *NODE, *files], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
    assert "# fail 0" in run.stdout and "# pass 0" not in run.stdout
