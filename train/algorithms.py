"""The off-policy algorithms ``puma-train`` can use: SB3's SAC and sb3-contrib's TQC and CrossQ.

All three share SAC's constructor arguments (``train.training.sac.sac_kwargs``); TQC adds truncated quantile
critics, CrossQ drops the target network and batch-normalizes its critics. ``python -m
train.studies.time_to_target RUN_DIR ...`` compares the wall time runs took to reach a tracking target.
"""

from __future__ import annotations

from typing import Any, Literal

AlgorithmName = Literal["sac", "tqc", "crossq"]
ALGORITHM_NAMES: tuple[str, ...] = ("sac", "tqc", "crossq")


def algorithm_class(name: str) -> Any:
    """The SB3 class of an algorithm name (sb3-contrib needed for tqc and crossq)."""
    if name == "sac":
        from stable_baselines3 import SAC

        return SAC
    if name in ("tqc", "crossq"):
        try:
            import sb3_contrib
        except ImportError:
            raise ValueError(f"algorithm {name!r} needs sb3-contrib: pip install sb3-contrib") from None
        return sb3_contrib.TQC if name == "tqc" else sb3_contrib.CrossQ
    raise ValueError(f"unknown algorithm {name!r}; valid: {', '.join(ALGORITHM_NAMES)}")
