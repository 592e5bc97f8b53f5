"""The project documents its own model: code, tests and docs cite ``docs/``, nothing outside.

Two checks over the text files of ``src/``, ``tests/``, ``benchmarks/``, ``docs/`` and
``README.md``:

- no file refers to the notes and parameter tables the project started from outside the
  repository (``model-notes``, a ``parameters.md`` that is not ``docs/parameters.md``, the
  ``shared/reference`` folder); their content is restated in ``docs/model.md`` and
  ``docs/parameters.md``;
- every ``docs/<name>.md`` cited exists, and so does every section it is cited with: a number
  (``docs/model.md §4``, ``§6.2``) or a quoted heading (``docs/model.md, section
  "Linearisation"``, ``docs/mount-design.md, "The default mount"``).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCANNED = ("src", "tests", "benchmarks", "docs", "README.md")
SUFFIXES = {".py", ".md", ".toml", ".json", ".txt", ".cfg", ".ini", ".yml", ".yaml", ".rst", ".html"}
SKIPPED_FOLDERS = {"__pycache__", ".pytest_cache", ".ruff_cache", ".hypothesis"}
THIS_FILE = Path(__file__).resolve()


# Citations of sources outside the repository.
OUTSIDE = (
    re.compile(r"model-notes"),
    re.compile(r"shared/reference"),
    re.compile(r"paper-hydraulic-mounts-full-vehicle"),
)
PARAMETERS_MD = re.compile(r"parameters\.md")
# docs/<name>.md, optionally followed by a section: "§N[.M]" or a quoted heading, possibly
# after ", section" (the quote may open on the next line of a comment or docstring).
CITATION = re.compile(
    r"docs/(?P<file>[A-Za-z0-9_-]+)\.md`{0,2}"
    r"(?:"
    r"[,;]?\s*(?:section\s*|sections\s*)?§\s?(?P<number>\d+(?:\.\d+)*)"
    r"|"
    r"[,;]?[\s#]*\(?(?:section[\s#]+)?[\"'“‘](?P<heading>[^\"'”’\n]+)[\"'”’]"
    r")?"
)
HEADING = re.compile(r"^#{1,6}\s+(?:(?P<number>\d+(?:\.\d+)*)\.?\s+)?(?P<title>.+?)\s*#*\s*$", re.MULTILINE)


def _relative(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _scanned_files() -> list[Path]:
    files = []
    for name in SCANNED:
        top = ROOT / name
        if top.is_file():
            files.append(top)
            continue
        for path in sorted(top.rglob("*")):
            parts = set(path.relative_to(ROOT).parts)
            if parts & SKIPPED_FOLDERS or any(p.endswith(".egg-info") for p in parts):
                continue
            if path.is_file() and path.suffix in SUFFIXES and path.resolve() != THIS_FILE:
                files.append(path)
    return files


FILES = _scanned_files()


def _line(text: str, position: int) -> str:
    start = text.rfind("\n", 0, position) + 1
    end = text.find("\n", position)
    return text[start : end if end >= 0 else len(text)].strip()


def _outside_citations(relative: str, text: str) -> list[str]:
    found = []
    for pattern in OUTSIDE:
        found += [_line(text, m.start()) for m in pattern.finditer(text)]
    in_docs = relative.startswith("docs/")
    for m in PARAMETERS_MD.finditer(text):
        before = text[max(0, m.start() - 5) : m.start()]
        # docs/parameters.md, or a relative link to it from inside docs/
        if before == "docs/" or (in_docs and (before.endswith("](") or before.endswith("./"))):
            continue
        found.append(_line(text, m.start()))
    return list(dict.fromkeys(found))


def _sections(path: Path) -> tuple[set[str], set[str]]:
    """Numbers and headings (case-folded, without their number) of the sections of a file.

    A heading that ends in a parenthesis, such as "Linear limits (the closed forms the tests
    use)", is also known without it.
    """
    numbers, titles = set(), set()
    in_code = False
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.lstrip().startswith("```"):
            in_code = not in_code
            continue
        if in_code:
            continue
        m = HEADING.match(line)
        if m:
            if m.group("number"):
                numbers.add(m.group("number"))
            title = m.group("title").strip().casefold()
            titles.add(title)
            if title.endswith(")") and " (" in title:
                titles.add(title[: title.index(" (")])
    return numbers, titles


def test_nothing_cites_sources_outside_the_repository() -> None:
    offending = []
    for path in FILES:
        relative = _relative(path)
        text = path.read_text(encoding="utf-8", errors="replace")
        offending += [f"{relative}: {line}" for line in _outside_citations(relative, text)]
    assert not offending, "cite docs/model.md or docs/parameters.md instead:\n" + "\n".join(offending)


def test_cited_documents_and_sections_exist() -> None:
    missing = []
    cited = 0
    for path in FILES:
        relative = _relative(path)
        text = path.read_text(encoding="utf-8", errors="replace")
        for m in CITATION.finditer(text):
            cited += 1
            target = ROOT / "docs" / f"{m.group('file')}.md"
            where = f"{relative}: {_line(text, m.start())}"
            if not target.is_file():
                missing.append(f"{where} (no file docs/{m.group('file')}.md)")
                continue
            numbers, titles = _sections(target)
            number, heading = m.group("number"), m.group("heading")
            if number and number not in numbers:
                missing.append(f"{where} (docs/{m.group('file')}.md has no section {number})")
            if heading and " ".join(heading.split()).casefold() not in titles:
                missing.append(f"{where} (docs/{m.group('file')}.md has no section {heading!r})")
    assert cited > 0
    assert not missing, "broken citations of docs/:\n" + "\n".join(missing)


@pytest.mark.parametrize(
    ("citation", "number", "heading"),
    [
        ("docs/model.md §4", "4", None),
        ("docs/model.md, §6.2", "6.2", None),
        ('docs/model.md, section "Linearisation"', None, "Linearisation"),
        ('docs/model.md, section\n"Linearisation"', None, "Linearisation"),
        ("docs/model.md, section\n# 'Rigid-body equations'", None, "Rigid-body equations"),
        ('docs/mount-design.md, "The default mount"', None, "The default mount"),
        ('docs/hydraulic-mount.md ("Sizing a mount to its rate")', None, "Sizing a mount to its rate"),
        ("``docs/hydraulic-mount.md`` derives them", None, None),
        ("docs/hydraulic-mount.md, sizing by similarity", None, None),
    ],
)
def test_citation_forms_are_read(citation: str, number: str | None, heading: str | None) -> None:
    m = CITATION.search(citation)
    assert m is not None
    assert (m.group("number"), m.group("heading")) == (number, heading)


def test_outside_citations_are_recognised() -> None:
    assert _outside_citations("src/x.py", "see model-notes section 3")
    assert _outside_citations("src/x.py", 'source = "parameters.md: C1"')
    assert _outside_citations("src/x.py", "in shared/reference/ beside")
    assert not _outside_citations("src/x.py", 'source = "docs/parameters.md §5: C1"')
    assert not _outside_citations("docs/model.md", "[`docs/parameters.md`](parameters.md)")
    assert _outside_citations("README.md", "[the parameters](parameters.md)")
