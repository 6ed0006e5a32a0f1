"""What the repository refers to, a reader of the repository can open: no tracked file names a
path outside the repository (a sibling checkout, an absolute home or work folder), a document
that is not in it (a "spec" or style file kept elsewhere) or an issue by number, every Markdown
file it names and every relative link of its Markdown pages exists, and every section of
docs/model.md and every view of docs/figures.md it cites by number is there. Citations of the
paper and of published data (authors, title, DOI, URL) are welcome; the model's own document is
docs/model.md.

Not in the unit tier (tests/conftest.py): it asks git for the tracked files (``git ls-files``),
a subprocess; it is skipped where the tree is no git checkout."""

from __future__ import annotations

import re
import shutil
import subprocess
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SELF = Path(__file__).resolve().relative_to(ROOT).as_posix()  # names the patterns it seeks
THIRD_PARTY = ("frontend/vendor/",)  # vendored as released, not ours to reword

# What a reader of the repository cannot open, with what to write instead.
OUTSIDE = {
    "a path outside the repository": re.compile(
        r"\.\./shared\b|\bshared/spec\b|/work/|/home/\w|/Users/\w|/root/\w"
    ),
    "an issue or finding by number (a reader has no issues: say what the code does)": re.compile(
        r"\b(?:issue|finding)s?\s+#?\d+\b|\btest_\d+_\w+", re.IGNORECASE
    ),
    "a specification kept outside the repository (cite docs/model.md or docs/figures.md)": (
        re.compile(r"\bspec(?:'s)?\s+(?:section|§)|§\s*\d|\bthe\s+spec\b|\bspec's\b", re.IGNORECASE)
    ),
}
MARKDOWN_NAME = re.compile(r"(?<![\w./-])([A-Za-z0-9_][\w./-]*\.md)\b")
LINK = re.compile(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")  # [text](target "title")
NUMBERS = r"(\d+(?:(?:\s*,\s*|\s+(?:to|and)\s+)\d+)*)"
SECTIONS = (
    re.compile(r"docs/model\.md`?\s+sections?\s+" + NUMBERS),
    re.compile(r"\bsections?\s+" + NUMBERS + r"\s+of\s+`?docs/model\.md"),
)
VIEWS = (
    re.compile(r"\bviews?\s+" + NUMBERS + r"\s+(?:of\s+)?\(?`?docs/figures\.md", re.IGNORECASE),
    re.compile(r"docs/figures\.md`?\s+views?\s+" + NUMBERS),
)


@cache
def tracked() -> dict[str, str]:
    """The text of every tracked file (but binary, third-party and this one), by path."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    listed = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True, timeout=60
    ).stdout.decode()
    texts = {}
    for name in listed.split("\0"):
        path = ROOT / name
        if not name or name == SELF or name.startswith(THIRD_PARTY) or not path.is_file():
            continue
        data = path.read_bytes()
        if b"\0" in data:
            continue
        try:
            texts[name] = data.decode("utf-8")
        except UnicodeDecodeError:
            continue
    assert "README.md" in texts and "docs/model.md" in texts
    return texts


def found(pattern: re.Pattern[str]) -> list[str]:
    """``path:line: text`` of every match of ``pattern`` in the tracked files."""
    return [
        f"{name}:{text.count(chr(10), 0, match.start()) + 1}: {match.group(0)!r}"
        for name, text in tracked().items()
        for match in pattern.finditer(text)
    ]


def numbers(text: str) -> set[int]:
    found = {int(n) for n in re.findall(r"\d+", text)}
    for low, high in re.findall(r"(\d+)\s+to\s+(\d+)", text):
        found |= set(range(int(low), int(high) + 1))
    return found


@pytest.mark.parametrize("what", sorted(OUTSIDE))
def test_no_tracked_file_refers_outside_the_repository(what: str) -> None:
    bad = found(OUTSIDE[what])
    assert not bad, f"{len(bad)} references to {what}:\n" + "\n".join(bad)


def test_every_markdown_file_named_exists() -> None:
    missing = []
    for name, text in tracked().items():
        folder = (ROOT / name).parent
        for match in MARKDOWN_NAME.finditer(text):
            target = match.group(1)
            if not any((base / target).is_file() for base in (ROOT, folder, DOCS)):
                missing.append(f"{name}: {target}")
    assert not missing, "Markdown files named but not in the repository:\n" + "\n".join(missing)


def test_every_relative_link_of_a_markdown_page_resolves_inside_the_repository() -> None:
    bad = []
    for name, text in tracked().items():
        if not name.endswith(".md"):
            continue
        for target in LINK.findall(text):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
                continue  # a URL or an anchor
            path = ((ROOT / name).parent / target.split("#")[0]).resolve()
            if not path.is_relative_to(ROOT) or not path.exists():
                bad.append(f"{name}: {target}")
    assert not bad, "links to what the repository does not hold:\n" + "\n".join(bad)


def test_cited_sections_of_the_model_and_views_exist() -> None:
    model = (DOCS / "model.md").read_text(encoding="utf-8")
    sections = {int(n) for n in re.findall(r"^## (\d+)\. ", model, flags=re.MULTILINE)}
    figures = (DOCS / "figures.md").read_text(encoding="utf-8")
    views = {int(n) for n in re.findall(r"^\| (\d+) \| ", figures, flags=re.MULTILINE)}
    assert sections == set(range(1, 10)) and views == set(range(1, 16))
    bad = []
    for name, text in tracked().items():
        for patterns, known, page in (
            (SECTIONS, sections, "docs/model.md section"),
            (VIEWS, views, "view of docs/figures.md"),
        ):
            for pattern in patterns:
                for match in pattern.finditer(text):
                    if not numbers(match.group(1)) <= known:
                        bad.append(f"{name}: {match.group(0)!r} (no such {page})")
    assert not bad, "\n".join(bad)
