"""Provenance stays inside the repository: no code, config or doc points at files a user does not
have (a planning folder, an early experiment's notes, the work machine's paths) or at tracker
issues by number."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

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


def tracked_files(root: Path = REPO) -> list[Path] | None:
    """What git tracks in the checkout ``root`` (None without git or outside a git checkout)."""
    if shutil.which("git") is None:
        return None
    proc = subprocess.run(["git", "ls-files", "-z"], cwd=root, capture_output=True, text=True)
    if proc.returncode != 0:
        return None
    return [root / name for name in proc.stdout.split("\0") if name]


def project_files(root: Path = REPO) -> list[Path]:
    """The project's text files: what git tracks (a local notes file, a venv or a run folder is no
    part of the project); without git, every file below the checkout less the usual build and cache
    folders."""
    tracked = tracked_files(root)
    if tracked is not None:
        return [p for p in tracked if p.is_file() and (p.suffix in SUFFIXES or p == root / ".ci" / "run")]
    files = [root / ".ci" / "run"]
    for path in root.rglob("*"):
        parts = set(path.relative_to(root).parts)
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


def test_the_scan_reads_what_git_tracks(tmp_path):
    if shutil.which("git") is None:
        pytest.skip("git is not installed: the scan walks the folder instead")
    env = {"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t"}
    (tmp_path / "tracked.md").write_text("tracked\n")
    (tmp_path / "notes.md").write_text("a local note, never committed\n")
    for cmd in (["init", "-q"], ["add", "tracked.md"], ["commit", "-q", "-m", "one file"]):
        subprocess.run(["git", *cmd], cwd=tmp_path, env={**os.environ, **env}, check=True, capture_output=True)
    assert project_files(tmp_path) == [tmp_path / "tracked.md"]
