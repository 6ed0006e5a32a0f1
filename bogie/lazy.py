"""Lazy package exports: a package's ``__init__`` writes what it exports as imports under
``if TYPE_CHECKING:`` (what readers and type checkers see), and ``exports`` reads those
statements from its source, so that each name is imported on its first use; a submodule is
imported on its first use as an attribute too (``import bogie; bogie.model.presets``).

Why: importing one light module of a package (``bogie.errors``, ``bogie.studies.options``)
runs the ``__init__`` of every package above it, and eager re-exports there would import the
compiled engine (numba, scipy: about a second). The service's process then imports only what
it uses: the API, the studies' declarations and, through them, numba and the integrator's
front, but not scipy's optimisers (``tests/bogie/test_lazy.py``; ``bench/bench_warm_start.py``
times a start). The sources must be installed (``exports`` reads the ``__init__``'s source).

    if TYPE_CHECKING:
        from bogie.model.system import BOGIE as BOGIE
    else:
        __getattr__, __dir__, __all__ = exports(__name__, __file__)

A name exported so cannot be a submodule's too: importing the submodule would set the
package's attribute to the module (``exports`` refuses it).
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any


def _declared(source: str) -> dict[str, tuple[str, str]]:
    """name -> (module, attribute) of every ``from module import attribute [as name]`` under
    ``if TYPE_CHECKING:`` in ``source``."""
    origins: dict[str, tuple[str, str]] = {}
    for node in ast.parse(source).body:
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
            for statement in node.body:
                if (
                    not isinstance(statement, ast.ImportFrom)
                    or statement.level > 0  # relative
                    or statement.module is None
                ):
                    raise TypeError("only `from package.module import name` under TYPE_CHECKING")
                for alias in statement.names:
                    origins[alias.asname or alias.name] = (statement.module, alias.name)
    return origins


def exports(
    package: str, init_file: str
) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """The ``__getattr__``, ``__dir__`` and ``__all__`` of ``package``, whose ``__init__`` is
    ``init_file``: its names declared under ``if TYPE_CHECKING:``, each imported on first use
    and then kept as a plain attribute of the package."""
    origins = _declared(Path(init_file).read_text(encoding="utf-8"))
    for name, (module_name, _) in origins.items():
        # Importing a submodule sets the package's attribute of its name to the module.
        if module_name != package and importlib.util.find_spec(f"{package}.{name}"):
            raise TypeError(f"{package}.{name} is a submodule: no other export may take its name")

    def __getattr__(name: str) -> Any:
        if name in origins:
            module_name, attribute = origins[name]
        elif not name.startswith("__") and importlib.util.find_spec(f"{package}.{name}"):
            module_name, attribute = package, name  # a submodule, not exported
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        if module_name == package:  # one of its own submodules
            value = importlib.import_module(f"{package}.{attribute}")
        else:
            value = getattr(importlib.import_module(module_name), attribute)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(origins))

    return __getattr__, __dir__, sorted(origins)
