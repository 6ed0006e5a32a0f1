"""The layering of the code, machine-checked: each floor imports only the floors below it.

The floors, from the bottom (docs/development.md's "Layout" says what each holds):

1. ``bogie.dynamics``: the generic engine (integrator, sections, sweeps, continuation); it
   knows no bogie, so it imports neither ``bogie.model`` nor anything above it;
2. ``bogie.model``: the bogie's parameters, presets and equations (docs/model.md);
3. ``bogie.studies``: what a user runs (options, studies, figures, the registry);
4. ``bogie.cli`` and ``bogie.client``: the command line and the service's Python client; no
   floor below imports them, only ``bogie.client`` speaks HTTP, and only the command line
   imports it;
5. ``app``: the service, which uses the core only through ``APP_MAY_IMPORT`` (the package's
   public names, its errors, the study registry, the executors and the kernels), never the
   engine's internals.

Within ``bogie.studies`` each built-in study is a room, a package with its options and core
functions and its declaration in the module ``study``; the declarations are on top: no module
of the core imports one but another declaration (the registry finds them as it runs), and the
generic modules (``GENERIC``: the registry, the cost physics) import no room at all.

The core (``bogie``, every floor but the service) imports no web framework, server, database or
logging configuration: ``FORBIDDEN`` lists, per package, the prefixes it must never import.

Within the engine the periodic orbits have floors of their own (``ORBIT_FLOORS``): the points
of a branch, their special points (events), the continuation, the tree of branches. No module
of the core imports itself back through others: its imports, a function's and a type
checker's among them, have no cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# package -> prefixes it must never import
FORBIDDEN = {
    "bogie": ("app", "fastapi", "starlette", "uvicorn", "sqlite3", "logging.config"),
    "bogie/dynamics": ("bogie.model", "bogie.studies", "bogie.cli", "bogie.client"),
    "bogie/model": ("bogie.studies", "bogie.cli", "bogie.client"),
    "bogie/studies": ("bogie.cli", "bogie.client"),
}


def is_module(name: str) -> bool:
    """Whether ``name`` is a module of the repository (a file, or a package's folder)."""
    path = ROOT / name.replace(".", "/")
    return path.with_suffix(".py").exists() or (path / "__init__.py").exists()


def imported_modules(path: Path) -> set[str]:
    """Modules imported, ``from a import b`` counted as ``a.b`` where ``b`` is a module."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                module = f"{node.module}.{alias.name}"
                names.add(module if is_module(module) else node.module)
    return names


# The one web module of the core: bogie.client, the service's client for notebooks (the issue
# asks for it as bogie.client); nothing else of the core speaks HTTP, and nothing imports it
# but the command line, its neighbour on the top floor (``bogie sweep --server URL --preset
# NAME`` reads a user preset from a service through it).
WEB = ("httpx", "httpx2")
CLIENT_USERS = ("bogie/cli.py",)


def test_only_the_client_speaks_http() -> None:
    for path in sorted((ROOT / "bogie").rglob("*.py")):
        if path == ROOT / "bogie" / "client.py":
            continue
        where = path.relative_to(ROOT)
        for name in imported_modules(path):
            assert name.split(".")[0] not in WEB, f"{where} imports {name}"
            if where.as_posix() not in CLIENT_USERS:
                assert name != "bogie.client", f"{where} imports bogie.client"


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_layers_import_only_downwards(package: str) -> None:
    files = sorted((ROOT / package).rglob("*.py"))
    assert files
    for path in files:
        for name in imported_modules(path):
            for forbidden in FORBIDDEN[package]:
                assert not (name == forbidden or name.startswith(forbidden + ".")), (
                    f"{path.relative_to(ROOT)} imports {name}"
                )


# What the service may use of the core: the package's public names, its errors, the study
# registry (and the options it declares), the executors it feeds and the kernels it warms up
# on them; never engine internals.
APP_MAY_IMPORT = (
    "bogie",
    "bogie.errors",
    "bogie.studies.registry",
    "bogie.dynamics.executors",
    "bogie.dynamics.dask_executor",
    "bogie.studies.kernels",
)


def test_the_service_uses_the_registry_not_the_engine() -> None:
    files = sorted((ROOT / "app").rglob("*.py"))
    assert files
    for path in files:
        for name in imported_modules(path):
            if name == "bogie" or name.startswith("bogie."):
                assert name in APP_MAY_IMPORT, f"{path.relative_to(ROOT)} imports {name}"


# The modules of bogie.studies that serve every study and know none.
GENERIC = ("bogie/studies/registry.py", "bogie/studies/cost.py", "bogie/studies/options.py")
STUDIES = ROOT / "bogie" / "studies"


def test_the_declarations_are_imported_by_no_core_module() -> None:
    declarations = {
        f"bogie.studies.{path.parent.name}.study" for path in STUDIES.glob("*/study.py")
    }
    rooms = {name.removesuffix(".study") for name in declarations}
    assert len(declarations) > 1
    for path in sorted((ROOT / "bogie").rglob("*.py")):
        where = path.relative_to(ROOT).as_posix()
        imported = imported_modules(path)
        if not (path.name == "study.py" and path.parent.parent == STUDIES):
            assert not imported & declarations, f"{where} imports {sorted(imported & declarations)}"
        if where in GENERIC:
            inside = {n for n in imported for r in rooms if n == r or n.startswith(r + ".")}
            assert not inside, f"{where} imports {sorted(inside)}"


# The periodic orbits' floors within the engine, from the bottom: the points of a branch and
# their settings, their special points (test functions, detection, location), the
# continuation, the branch switching and the tree.
ORBIT_FLOORS = (
    "bogie.dynamics.orbits",
    "bogie.dynamics.events",
    "bogie.dynamics.periodic",
    "bogie.dynamics.branching",
)


def test_the_periodic_orbit_modules_import_only_downwards() -> None:
    for floor, name in enumerate(ORBIT_FLOORS):
        above = set(ORBIT_FLOORS[floor + 1 :])
        imported = imported_modules(ROOT / (name.replace(".", "/") + ".py"))
        assert not imported & above, f"{name} imports {sorted(imported & above)}"


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_the_core_has_no_import_cycle() -> None:
    graph = {_module_name(path): imported_modules(path) for path in (ROOT / "bogie").rglob("*.py")}
    done: set[str] = set()

    def visit(path: list[str]) -> None:
        for name in sorted(graph[path[-1]] & graph.keys()):
            cycle = [*path[path.index(name) :], name] if name in path else []
            assert not cycle, "import cycle: " + " -> ".join(cycle)
            if name not in done:
                visit([*path, name])
        done.add(path[-1])

    for name in sorted(graph):
        if name not in done:
            visit([name])
