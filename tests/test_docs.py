"""The Markdown docs render: every table's delimiter row and body rows have as many cells as its
header (GitHub-flavoured Markdown shows a table whose delimiter row differs as plain text)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted([ROOT / "README.md", ROOT / "benchmarks" / "RESULTS.md", *(ROOT / "docs").rglob("*.md")])
DELIMITER = re.compile(r"\|?\s*:?-+:?\s*(\|\s*:?-+:?\s*)*\|?")


def cell_count(row: str) -> int:
    """Cells of a table row: the unescaped pipes between its outer ones, plus one."""
    inner = row.strip().removeprefix("|").removesuffix("|")
    return len(re.split(r"(?<!\\)\|", inner))


def table_errors(text: str) -> list[str]:
    lines = text.split("\n")
    errors = []
    for i in range(1, len(lines)):
        if "|" not in lines[i] or not DELIMITER.fullmatch(lines[i].strip()):
            continue
        header = cell_count(lines[i - 1])
        if cell_count(lines[i]) != header:
            errors.append(f"line {i + 1}: delimiter of {cell_count(lines[i])} cells under a header of {header}")
        j = i + 1
        while j < len(lines) and lines[j].strip().startswith("|"):
            if cell_count(lines[j]) != header:
                errors.append(f"line {j + 1}: {cell_count(lines[j])} cells in a table of {header}")
            j += 1
    return errors


@pytest.mark.parametrize("path", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_table_has_the_cells_of_its_header(path: Path):
    assert table_errors(path.read_text(encoding="utf-8")) == []


def test_a_short_delimiter_and_a_long_row_are_found():
    text = "| a | b |\n|---|---|---:|\n| 1 | 2 |\n\n| a | b |\n|---|---|\n| 1 | 2 | 3 |\n| 1 \\| 2 | 3 |\n"
    assert table_errors(text) == ["line 2: delimiter of 3 cells under a header of 2", "line 7: 3 cells in a table of 2"]


def slow_tests(folder: Path) -> list[str]:
    """``file::name`` of every test function marked ``slow`` under ``folder``."""
    found = []
    for path in sorted(folder.glob("test_*.py")):
        text = path.read_text(encoding="utf-8")
        for mark in re.finditer(r"^@pytest\.mark\.slow\b", text, flags=re.MULTILINE):
            name = re.compile(r"^def (\w+)", re.MULTILINE).search(text, mark.end())
            found.append(f"{path.name}::{name.group(1)}")
    return found


def listed(test: str, readme: str) -> bool:
    """Whether tests/README.md names ``test`` in backticks, itself or by a ``prefix*`` pattern."""
    return any(
        test == entry or (entry.endswith("*") and test.startswith(entry[:-1]))
        for entry in re.findall(r"`([\w.]+::[\w*]+)`", readme)
    )


def test_every_slow_test_is_listed_with_what_it_needs():
    tests = Path(__file__).parent
    readme = (tests / "README.md").read_text(encoding="utf-8")
    slow = slow_tests(tests)
    assert len(slow) >= 4, slow
    assert [test for test in slow if not listed(test, readme)] == []
    assert not listed("test_env.py::test_wheel_runs", readme)  # a pattern matches its own file only


def test_the_readme_shows_what_the_main_job_printed():
    """The README's summary block is the file ``docs/examples/regenerate.sh`` has puma-eval write."""
    block = re.search(r"^```text\n(.*?)^```", (ROOT / "README.md").read_text(encoding="utf-8"), re.S | re.M)
    assert block is not None
    assert block.group(1) == (ROOT / "docs" / "results" / "summary.txt").read_text(encoding="utf-8")
