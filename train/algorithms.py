"""The algorithms ``puma-train`` can use, and how a trained policy is loaded to act as it was trained.

Off-policy: SB3's SAC and sb3-contrib's TQC and CrossQ, which share SAC's constructor arguments
(``train.training.models.sac_kwargs``); TQC adds truncated quantile critics, CrossQ drops the target
network and batch-normalizes its critics. On-policy: SB3's PPO (``train.training.models.ppo_kwargs``).
``python -m train.studies.time_to_target RUN_DIR ...`` compares the wall time runs took to reach a
tracking target.

A model trained on normalized observations (SB3's ``VecNormalize``) has its statistics saved beside
it (``vec_normalize_file``: ``vecnormalize.pkl``, as RL Zoo names it); ``load_policy`` loads the
model with them, so that it is scored on the observations it learned on.
"""

from __future__ import annotations

import pickle
import re
from pathlib import Path
from typing import Any, Literal

import numpy as np

AlgorithmName = Literal["sac", "tqc", "crossq", "ppo"]
ALGORITHM_NAMES: tuple[str, ...] = ("sac", "tqc", "crossq", "ppo")
VEC_NORMALIZE_FILE = "vecnormalize.pkl"
_CHECKPOINT = re.compile(r"^(?P<prefix>.+)_(?P<steps>\d+)_steps\.zip$")


def algorithm_class(name: str) -> Any:
    """The SB3 class of an algorithm name (sb3-contrib needed for tqc and crossq)."""
    if name in ("sac", "ppo"):
        from stable_baselines3 import PPO, SAC

        return SAC if name == "sac" else PPO
    if name in ("tqc", "crossq"):
        try:
            import sb3_contrib
        except ImportError:
            raise ValueError(f"algorithm {name!r} needs sb3-contrib: pip install sb3-contrib") from None
        return sb3_contrib.TQC if name == "tqc" else sb3_contrib.CrossQ
    raise ValueError(f"unknown algorithm {name!r}; valid: {', '.join(ALGORITHM_NAMES)}")


def vec_normalize_file(model_path: Path) -> Path:
    """Where the ``VecNormalize`` statistics of a saved model are: ``vecnormalize.pkl`` beside it,
    or for a checkpoint ``<prefix>_<N>_steps.zip`` SB3's ``<prefix>_vecnormalize_<N>_steps.pkl``."""
    match = _CHECKPOINT.match(model_path.name)
    if match:
        return model_path.with_name(f"{match['prefix']}_vecnormalize_{match['steps']}_steps.pkl")
    return model_path.with_name(VEC_NORMALIZE_FILE)


class NormalizedPolicy:
    """A model that acts on observations normalized as in its training: ``predict`` normalizes with
    the saved ``VecNormalize`` statistics (frozen) and then asks the model."""

    def __init__(self, model: Any, vec_normalize: Any) -> None:
        self.model = model
        self.vec_normalize = vec_normalize

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        return self.vec_normalize.normalize_obs(np.asarray(obs))

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = False) -> tuple[np.ndarray, Any]:  # fmt: skip
        return self.model.predict(self.normalize(obs), state, episode_start, deterministic)


def read_vec_normalize(path: Path) -> Any:
    """The ``VecNormalize`` SB3 pickled (``VecNormalize.save``), without an env: enough to normalize."""
    with path.open("rb") as stream:
        vec_normalize = pickle.load(stream)
    if not hasattr(vec_normalize, "normalize_obs"):
        raise ValueError(f"{path}: expected SB3 VecNormalize statistics, got {type(vec_normalize).__name__}")
    return vec_normalize


def load_policy(algorithm: str, model_path: Path, stats: Path | None = None) -> Any:
    """The model of ``model_path`` on the CPU; with ``stats`` (``VecNormalize`` statistics, e.g.
    ``vec_normalize_file(model_path)``) that normalize observations, wrapped in ``NormalizedPolicy``."""
    model = algorithm_class(algorithm).load(str(model_path), device="cpu")
    return model if stats is None else normalized_policy(model, read_vec_normalize(stats))


def normalized_policy(model: Any, vec_normalize: Any) -> Any:
    """``model`` acting on observations normalized with ``vec_normalize`` (when it normalizes them);
    ValueError when the statistics are of another size than the model's observation (another run's)."""
    if not vec_normalize.norm_obs:
        return model
    stats_shape = tuple(getattr(getattr(vec_normalize, "obs_rms", None), "mean", np.zeros(0)).shape)
    if stats_shape != tuple(model.observation_space.shape):
        raise ValueError(
            f"its statistics normalize observations of shape {stats_shape}, the model observes "
            f"{tuple(model.observation_space.shape)}: they are another run's"
        )
    return NormalizedPolicy(model, vec_normalize)
