"""The packages' lazy exports (bogie.lazy): every declared name is its origin's object, and a
light module of the core costs no compiled engine (the service's process starts sooner)."""

from __future__ import annotations

import importlib
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from bogie.lazy import _declared

PACKAGES = ("bogie", "bogie.model", "bogie.dynamics", "bogie.studies")


@pytest.mark.parametrize("name", PACKAGES)
def test_every_export_is_the_object_its_import_names(name: str) -> None:
    package = importlib.import_module(name)
    assert package.__file__ is not None
    with open(package.__file__, encoding="utf-8") as source:
        origins = _declared(source.read())
    assert origins and sorted(origins) == package.__all__
    for export, (module, attribute) in origins.items():
        origin = importlib.import_module(module)
        expected = (
            importlib.import_module(f"{module}.{attribute}")
            if module == name
            else getattr(origin, attribute)
        )
        assert getattr(package, export) is expected
        assert export in dir(package)


def test_a_submodule_is_imported_on_its_first_use_as_an_attribute() -> None:
    code = "import bogie; print(bogie.model.presets.DEFAULT, bogie.dynamics.integrate.__name__)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.split() == ["gao2012", "integrate"]


def _package(root: Path, init: str, **modules: str) -> None:
    (root / "lazy_probe").mkdir()
    (root / "lazy_probe" / "__init__.py").write_text(textwrap.dedent(init))
    for name, source in modules.items():
        (root / "lazy_probe" / f"{name}.py").write_text(source)


INIT = """
    from typing import TYPE_CHECKING
    from bogie.lazy import exports
    if TYPE_CHECKING:
        {imports}
    else:
        __getattr__, __dir__, __all__ = exports(__name__, __file__)
"""


@pytest.mark.parametrize(
    ("imports", "refused"),
    [
        ("from .tools import run as run", "only `from package.module import name`"),
        ("import lazy_probe.tools as tools", "only `from package.module import name`"),
        ("from lazy_probe.tools import tools as tools", "lazy_probe.tools is a submodule"),
    ],
)
def test_what_a_lazy_package_cannot_declare(tmp_path: Path, imports: str, refused: str) -> None:
    _package(tmp_path, INIT.format(imports=imports), tools="def run(): pass\ntools = run\n")
    code = "import lazy_probe"
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path
    )
    assert done.returncode == 1 and refused in done.stderr


def test_an_unknown_name_is_an_attribute_error() -> None:
    import bogie

    with pytest.raises(AttributeError, match="module 'bogie' has no attribute 'simulat'"):
        bogie.simulat  # noqa: B018
    assert not hasattr(bogie, "simulat")


def test_the_light_modules_import_no_compiled_engine() -> None:
    # The errors, parameters, presets and study options, and the service's module: what the
    # server imports before it answers, without numba or scipy (about a second on 2 cores);
    # and the figures' conventions (the classifier's words among them).
    light = (
        "bogie.errors, bogie.model.params, bogie.model.presets, bogie.studies.options, app.main, "
        "bogie.studies.figure_style"
    )
    code = f"import sys, {light}; print(sorted({{'numba', 'scipy'}} & set(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
    # The app built (its routes need every study's options): the engine, not scipy's
    # optimisers, which only the continuation, the calibration and the Hopf search call.
    code = (
        "import sys, app.main, app.settings; app.main.create_app(app.settings.load_settings()); "
        "print(sorted({'scipy.optimize', 'scipy.signal'} & set(sys.modules)))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
    # ...and the package's front still gives the engine, on first use.
    code = "import bogie, sys; bogie.simulate; print('numba' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "True"
