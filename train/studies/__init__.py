"""Measurement commands behind numbers in the docs and configs (``python -m train.studies.<name>``):
``seed_report`` (learned policies over seeds), ``reward_terms`` (each reward term per step),
``time_to_target`` (wall time to a validation RMS), ``ppo_sweep`` (PPO's settings one at a time),
``observation_scales`` (the observation peaks), ``results_table`` (the README's table from a
scorecard), ``compare_scorecards`` (two runs, row by row).
"""

from __future__ import annotations

from pathlib import Path


def print_and_write(text: str, path: Path | None) -> None:
    """Print a study's Markdown ``text``; with ``path``, also write it there (the docs include it),
    through a temporary file, so a failed write leaves the file as it was."""
    from puma_env.files import atomic_write_text

    print(text, end="")
    if path is not None:
        atomic_write_text(path, text)
