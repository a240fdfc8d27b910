"""Measurement commands behind numbers in the docs and configs (``python -m train.studies.<name>``):
``seed_report`` (learned policies over seeds), ``reward_terms`` (each reward term per step),
``time_to_target`` (wall time to a validation RMS), ``ppo_sweep`` (PPO's settings one at a time),
``observation_scales`` (the observation peaks), ``results_table`` (the README's table from a
scorecard), ``compare_scorecards`` (two runs, row by row).
"""

from __future__ import annotations

from pathlib import Path


def file_path_problem(option: str, path: Path) -> str | None:
    """Why ``OPTION PATH`` could not be written as a file (it is a folder, or below a file), or None:
    checked before a measurement, not after it."""
    if path.is_dir():
        return f"{option} {path} is a folder; give a file path"
    for parent in path.parents:
        if parent.exists():
            return None if parent.is_dir() else f"{option} {path}: {parent} is a file, not a folder"
    return None


def folder_path_problem(option: str, path: Path) -> str | None:
    """Why ``OPTION PATH`` could not be a folder to write into (it or a parent is a file), or None."""
    for folder in (path, *path.parents):
        if folder.exists():
            return None if folder.is_dir() else f"{option} {path}: {folder} is a file, not a folder"
    return None


def print_and_write(text: str, path: Path | None) -> None:
    """Print a study's Markdown ``text``; with ``path``, also write it there (the docs include it),
    through a temporary file, so a failed write leaves the file as it was."""
    from puma_env.files import atomic_write_text

    print(text, end="")
    if path is not None:
        atomic_write_text(path, text)
