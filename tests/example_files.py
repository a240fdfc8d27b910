"""The examples under ``docs/examples/``: the files there, not the ``__pycache__`` that Python
writes beside an example it imported (the user-controller example is imported by module name)."""

from __future__ import annotations

from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


def example_files() -> list[Path]:
    """Every example file, sorted."""
    return sorted(p for p in EXAMPLES.iterdir() if p.is_file())
