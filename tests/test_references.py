"""Provenance stays inside the repository: no code, config or doc points at files a user does not
have (a planning folder, an early experiment's notes, the work machine's paths) or at tracker
issues by number."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SUFFIXES = {".py", ".md", ".yaml", ".yml", ".toml", ".txt", ".cfg", ".ini", ".json", ".csv"}
SKIP = {".git", "runs", "build", "dist", "__pycache__", ".pytest_cache", ".ruff_cache", "logs"}
# Assembled from parts, so that this file does not match itself.
FORBIDDEN = re.compile(
    "|".join(
        [
            "shared" + "/",
            "measurements" + r"\.md",
            "assignment" + r"\.md",
            "proto" + "type",
            "/" + "work" + "/",
            r"\bissues? ?#?\d+",
        ]
    ),
    re.IGNORECASE,
)


def project_files() -> list[Path]:
    files = [REPO / ".ci" / "run"]
    for path in REPO.rglob("*"):
        parts = set(path.relative_to(REPO).parts)
        if (
            path.is_file()
            and path.suffix in SUFFIXES
            and not parts & SKIP
            and not any(p.startswith(".venv") for p in parts)
        ):
            files.append(path)
    return files


def test_no_reference_outside_the_repository():
    hits = []
    for path in project_files():
        for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if FORBIDDEN.search(line):
                hits.append(f"{path.relative_to(REPO)}:{number}: {line.strip()[:100]}")
    assert not hits, "\n".join(hits)
    assert len(project_files()) > 50  # the walk found the project
