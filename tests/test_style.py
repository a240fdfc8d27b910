"""The checkout is as the project writes code: ``ruff check`` and ``ruff format --check`` clean
(the rules in pyproject.toml), so a slip fails the README's test command, not only a reviewer."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("puma_env", "controllers", "train", "benchmarks", "tests", "docs")  # not a venv made in the checkout


@pytest.mark.parametrize("command", [["check"], ["format", "--check"]], ids=["check", "format"])
def test_ruff_is_clean(command):
    done = subprocess.run(
        [sys.executable, "-m", "ruff", *command, "--no-cache", *PACKAGES], cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-1000:]
