"""The course simulator's sample log (``pumasim_step_log.tsv``, see README.md for its provenance),
read by ``puma_env.identification.log`` (the format ``puma-identify`` reads)."""

from __future__ import annotations

from functools import cache
from pathlib import Path

from puma_env.identification.log import StepLog, read_step_log

LOG_PATH = Path(__file__).resolve().parent / "pumasim_step_log.tsv"

__all__ = ["LOG_PATH", "StepLog", "load_log"]


@cache
def load_log(path: Path = LOG_PATH) -> StepLog:
    return read_step_log(path)
