"""The deployment files stay honest: the compose files validate (Debian's docker-compose, no
engine needed), the image installs the way the README does and runs the service, and every
variable the compose files set is a setting the service knows and accepts."""

from __future__ import annotations

import re
import shutil
import subprocess
import tomllib
from pathlib import Path
from typing import Any

import pytest
import yaml

from app.settings import Settings, load_settings

ROOT = Path(__file__).resolve().parents[1]


def compose_config(*files: str) -> dict[str, Any]:
    if shutil.which("docker-compose") is None:
        pytest.fail("the deployment test needs Debian's docker-compose: apt-get install -y "
                    "docker-compose")  # fmt: skip
    arguments = [arg for name in files for arg in ("-f", name)]
    done = subprocess.run(["docker-compose", *arguments, "config"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    assert done.returncode == 0, done.stderr
    return yaml.safe_load(done.stdout)  # type: ignore[no-any-return]


def test_the_compose_files_validate() -> None:
    single = compose_config("compose.yaml")
    service = single["services"]["bogie-lab"]
    assert service["build"]["context"] == str(ROOT)
    assert service["ports"] == [{"published": 8000, "target": 8000}]
    assert service["volumes"] == ["bogie-data:/data:rw"] and "bogie-data" in single["volumes"]
    with_dask = compose_config("compose.yaml", "compose.dask.yaml")
    assert set(with_dask["services"]) == {"bogie-lab", "scheduler", "worker"}
    address = with_dask["services"]["bogie-lab"]["environment"]["BOGIE_DASK_SCHEDULER"]
    assert address == "tcp://scheduler:8786"
    assert "tcp://scheduler:8786" in with_dask["services"]["worker"]["command"]


def test_the_compose_environment_is_valid_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    environment = compose_config("compose.yaml", "compose.dask.yaml")["services"]["bogie-lab"][
        "environment"
    ]
    known = {f"BOGIE_{name.upper()}" for name in Settings.model_fields}
    assert set(environment) <= known
    for name, value in environment.items():
        monkeypatch.setenv(name, str(value))
    settings = load_settings()
    assert settings.token is None  # BOGIE_TOKEN= means no token, not an empty one
    assert settings.workers == 2 and settings.dask_scheduler == "tcp://scheduler:8786"


def test_the_image_installs_as_the_readme_does_and_serves() -> None:
    dockerfile = (ROOT / "Dockerfile").read_text(encoding="utf-8")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    first_command = re.search(r"```sh\n(.+)\n", readme)
    assert first_command is not None
    install = first_command.group(1).split(" && .venv/bin/bogie-lab")[0]
    assert install == "python3 -m venv .venv && .venv/bin/pip install -e ."
    assert f"RUN {install.rstrip('.')}'.[dask]'" in dockerfile
    assert 'CMD [".venv/bin/bogie-lab", "serve", "--host", "0.0.0.0", "--port", "8000"]' in (
        dockerfile
    )
    # Everything the package needs is copied in, and the build context leaves out the rest.
    copied = set(re.findall(r"^COPY (\S+)", dockerfile, flags=re.MULTILINE))
    packages = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "packages"
    ]["find"]["include"]
    needed = {name.rstrip("*").rstrip(".") for name in packages} | {"frontend", "pyproject.toml"}
    assert needed <= copied | {"README.md"}, needed - copied
    ignored = (ROOT / ".dockerignore").read_text().split()
    assert {".venv", "data", ".git"} <= set(ignored)
