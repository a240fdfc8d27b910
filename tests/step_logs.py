"""The shipped course-simulator log, cut to its step, for the identification tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

LOG = Path(__file__).resolve().parents[1] / "benchmarks" / "pumasim" / "pumasim_step_log.tsv"
ROWS = slice(4400, 5000)  # the step (row 4551) and the 0.8 s after it: enough to identify, quick to read
STEP_ROW = 151  # the step's row in the short log, 0-based


def write_short_log(path: Path) -> Path:
    """The log's rows ``ROWS`` at ``path``."""
    path.write_text("\n".join(LOG.read_text().splitlines()[ROWS]) + "\n")
    return path


def edited_log(tmp_path: Path, short_log: Path, edit: Callable[[list[list[str]]], None]) -> Path:
    """``short_log`` with ``edit`` applied to its rows of tab-separated cells, as ``tmp_path/bad.tsv``."""
    rows = [line.split("\t") for line in short_log.read_text().splitlines()]
    edit(rows)
    path = tmp_path / "bad.tsv"
    path.write_text("\n".join("\t".join(row) for row in rows) + "\n")
    return path
