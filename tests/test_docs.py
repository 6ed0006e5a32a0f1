"""docs/ stays small and whole: a size budget for every file, no generated HTML pages in git,
every docs/ file that README.md or a docs/ page points to exists, and so does every file that
scripts/docs_figures.py writes (cheap: nothing is recomputed; the script regenerates them), each
shown by the site's tutorial (docs/getting-started.md). The parameter table of docs/model.md is
the one scripts/docs_model_table.py writes, and the pages of studies and settings are those
scripts/docs_reference.py writes; the site (mkdocs.yml) lists every page; README.md stays a
short front door. The model's sections and the views keep their numbers, and the licence and
the citation agree with the package and with docs/model.md. (The site's build itself:
tests/test_docs_site.py, a subprocess.)"""

from __future__ import annotations

import importlib.util
import re
import struct
import tomllib
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
MOST_PER_FILE = 400_000  # bytes
MOST_IN_ALL = 4_000_000  # bytes
# Written by scripts/validation_report.py, not by scripts/docs_figures.py.
VALIDATION = {"validation.md", "validation"}
# Written by hand (the parameter table of model.md by scripts/docs_model_table.py), with the
# pages of the site (mkdocs.yml) and its API reference (api/: mkdocstrings reads the docstrings).
WRITTEN = {
    "model.md",
    "figures.md",
    "index.md",
    "getting-started.md",
    "cli.md",
    "python.md",
    "service.md",
    "performance.md",
    "development.md",
    "api",
}
# The site's tutorial, which shows every picture of scripts/docs_figures.py.
TUTORIAL = DOCS / "getting-started.md"
README_MOST_LINES = 150  # the README is the front door; the rest is the site's

LINK = re.compile(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")  # [text](target "title")
CODE_PATH = re.compile(r"`(docs/[^`\s*]+)`")  # `docs/file` in prose


def docs_files() -> list[Path]:
    return sorted(p for p in DOCS.rglob("*") if p.is_file())


def script(name: str) -> ModuleType:
    """scripts/NAME.py, imported without running it (its heavy imports are lazy)."""
    path = ROOT / "scripts" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def figures_script() -> ModuleType:
    return script("docs_figures")


def generated() -> list[str]:
    return [name for group in figures_script().FIGURES.values() for name in group]


def reference_pages() -> list[str]:
    """The pages scripts/docs_reference.py writes (studies, settings)."""
    return list(script("docs_reference").PAGES)


def references(page: Path) -> list[tuple[str, Path]]:
    """The files under docs/ that ``page`` points to: its relative Markdown links and images,
    and (for README.md) the ``docs/...`` paths it names in code spans."""
    text = page.read_text(encoding="utf-8")
    found: list[tuple[str, Path]] = []
    for target in LINK.findall(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue  # a URL or an anchor
        found.append((target, (page.parent / target.split("#")[0]).resolve()))
    if page.parent == ROOT:
        found += [(target, (ROOT / target).resolve()) for target in CODE_PATH.findall(text)]
    return [(target, path) for target, path in found if path.is_relative_to(DOCS)]


def test_every_docs_file_is_small() -> None:
    files = docs_files()
    big = {
        str(p.relative_to(ROOT)): p.stat().st_size
        for p in files
        if p.stat().st_size > MOST_PER_FILE
    }
    assert not big, f"files over {MOST_PER_FILE} bytes under docs/: {big}"
    total = sum(p.stat().st_size for p in files)
    assert total < MOST_IN_ALL, f"docs/ holds {total} bytes, more than {MOST_IN_ALL}"


def test_no_interactive_pages_in_docs() -> None:
    pages = [str(p.relative_to(ROOT)) for p in docs_files() if p.suffix in {".html", ".htm"}]
    assert not pages, (
        f"{pages}: the interactive pages are made on demand "
        "(scripts/docs_figures.py --html FOLDER, or --html FILE of a bogie command)"
    )


@pytest.mark.parametrize(
    "page",
    [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))],
    ids=lambda p: str(p.relative_to(ROOT)),
)
def test_referenced_docs_files_exist(page: Path) -> None:
    missing = [target for target, path in references(page) if not path.exists()]
    assert not missing, f"{page.relative_to(ROOT)} points to missing files: {missing}"


def test_the_tutorial_shows_the_generated_figures() -> None:
    shown = {path for _, path in references(TUTORIAL)}
    absent = [name for name in generated() if (DOCS / name).resolve() not in shown]
    assert not absent, f"{TUTORIAL.relative_to(ROOT)} does not point to {absent}"


def test_the_readme_is_a_short_front_door() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    lines = readme.count("\n")
    assert lines < README_MOST_LINES, (
        f"README.md has {lines} lines, at most {README_MOST_LINES - 1}: move the detail to a "
        "page under docs/ (the site, mkdocs.yml) and link it"
    )
    assert "](docs/dashboard.png)" in readme  # its one picture


def nav_pages(nav: object) -> list[str]:
    """The pages of mkdocs.yml's ``nav``, as paths under docs/."""
    if isinstance(nav, str):
        return [nav]
    if isinstance(nav, list):
        return [page for item in nav for page in nav_pages(item)]
    if isinstance(nav, dict):
        return [page for item in nav.values() for page in nav_pages(item)]
    return []


def test_the_site_lists_every_page() -> None:
    import yaml

    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    assert config["docs_dir"] == "docs"
    listed = nav_pages(config["nav"])
    assert len(listed) == len(set(listed)), listed
    missing = [page for page in listed if not (DOCS / page).is_file()]
    assert not missing, f"mkdocs.yml lists pages docs/ does not hold: {missing}"
    # Every page but the validation report's own (docs/validation/, linked from it).
    pages = {
        p.relative_to(DOCS).as_posix()
        for p in DOCS.rglob("*.md")
        if not p.relative_to(DOCS).as_posix().startswith("validation/")
    }
    unlisted = sorted(pages - set(listed))
    assert not unlisted, f"pages under docs/ that mkdocs.yml's nav does not list: {unlisted}"


def test_the_reference_pages_are_current() -> None:
    stale = script("docs_reference").stale()
    assert not stale, (
        f"docs/{', docs/'.join(stale)}: not what the code declares; run "
        "python scripts/docs_reference.py"
    )


def test_the_script_writes_what_docs_holds() -> None:
    names = generated()
    assert len(names) == len(set(names))
    missing = [name for name in names if not (DOCS / name).is_file()]
    assert not missing, f"run scripts/docs_figures.py: missing {missing}"
    known = {*names, *VALIDATION, *WRITTEN, *reference_pages()}
    stray = sorted(p.name for p in DOCS.iterdir() if p.name not in known)
    assert not stray, f"docs/ holds files no script writes: {stray}"


@pytest.mark.parametrize("name", [n for n in generated() if n.endswith(".png")])
def test_generated_pictures_are_png(name: str) -> None:
    head = (DOCS / name).read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR", name
    width, height = struct.unpack(">II", head[16:24])
    assert 400 <= width <= 2000 and 300 <= height <= 2000, (name, width, height)


def test_the_parameter_table_of_the_model_is_the_generated_one() -> None:
    page = (DOCS / "model.md").read_text(encoding="utf-8")
    tables = script("docs_model_table")
    assert page.count(tables.BEGIN) == 1 and page.count(tables.END) == 1
    assert tables.rewritten(page) == page, (
        "docs/model.md's parameter table is not BogieParams.table(): run "
        "python scripts/docs_model_table.py"
    )


def test_the_model_and_the_views_keep_their_numbers() -> None:
    # Code, docs and tests cite "docs/model.md section N" and "view N of docs/figures.md".
    model = (DOCS / "model.md").read_text(encoding="utf-8")
    headings = re.findall(r"^## (\d+)\. ", model, flags=re.MULTILINE)
    assert headings == [str(n) for n in range(1, 10)]
    figures = (DOCS / "figures.md").read_text(encoding="utf-8").split("## Where each view")[0]
    rows = re.findall(r"^\| (\d+) \| ", figures, flags=re.MULTILINE)
    assert rows == [str(n) for n in range(1, 16)]  # (a view added takes the next number)


def test_the_licence_and_the_citation_agree_with_the_package_and_the_model() -> None:
    import yaml

    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert (ROOT / "LICENSE").read_text(encoding="utf-8").startswith("BSD 3-Clause License")
    assert project["license"] == citation["license"] == "BSD-3-Clause"
    assert citation["cff-version"] == "1.2.0" and citation["version"] == project["version"]
    [paper] = citation["references"]
    model = (DOCS / "model.md").read_text(encoding="utf-8")
    words = " ".join(re.sub(r"^> ", "", model, flags=re.MULTILINE).split())  # (a quotation)
    assert paper["doi"] in model and " ".join(paper["title"].split()) in words
