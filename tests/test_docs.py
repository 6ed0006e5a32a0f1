"""docs/ stays small and whole: a size budget for every file, no generated HTML pages in git,
every docs/ file that README.md or a docs/ page points to exists, and so does every file that
scripts/docs_figures.py writes (cheap: nothing is recomputed; the script regenerates them). The
parameter table of docs/model.md is the one scripts/docs_model_table.py writes, the model's
sections and the views keep their numbers, and the licence and the citation agree with the
package and with docs/model.md."""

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
# Written by hand (the parameter table of model.md by scripts/docs_model_table.py).
WRITTEN = {"model.md", "figures.md"}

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
    big = {str(p.relative_to(ROOT)): p.stat().st_size for p in files
           if p.stat().st_size > MOST_PER_FILE}  # fmt: skip
    assert not big, f"files over {MOST_PER_FILE} bytes under docs/: {big}"
    total = sum(p.stat().st_size for p in files)
    assert total < MOST_IN_ALL, f"docs/ holds {total} bytes, more than {MOST_IN_ALL}"


def test_no_interactive_pages_in_docs() -> None:
    pages = [str(p.relative_to(ROOT)) for p in docs_files() if p.suffix in {".html", ".htm"}]
    assert not pages, (
        f"{pages}: the interactive pages are made on demand "
        "(scripts/docs_figures.py --html FOLDER, or --html FILE of a bogie command)"
    )


@pytest.mark.parametrize("page", [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))],
                         ids=lambda p: str(p.relative_to(ROOT)))  # fmt: skip
def test_referenced_docs_files_exist(page: Path) -> None:
    missing = [target for target, path in references(page) if not path.exists()]
    assert not missing, f"{page.relative_to(ROOT)} points to missing files: {missing}"


def test_readme_shows_the_generated_figures() -> None:
    shown = {path for _, path in references(ROOT / "README.md")}
    absent = [name for name in generated() if (DOCS / name).resolve() not in shown]
    assert not absent, f"README.md does not point to {absent}"


def test_the_script_writes_what_docs_holds() -> None:
    names = generated()
    assert len(names) == len(set(names))
    missing = [name for name in names if not (DOCS / name).is_file()]
    assert not missing, f"run scripts/docs_figures.py: missing {missing}"
    stray = sorted(p.name for p in DOCS.iterdir()
                   if p.name not in {*names, *VALIDATION, *WRITTEN})  # fmt: skip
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
    figures = (DOCS / "figures.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| (\d+) \| ", figures, flags=re.MULTILINE)
    assert rows == [str(n) for n in range(1, 12)]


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
