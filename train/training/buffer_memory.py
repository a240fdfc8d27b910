"""Whether a run's buffer fits this machine's memory, asked before the run (and by ``--check``),
without torch or SB3: SAC's (and TQC's, CrossQ's) replay buffer of ``sac.buffer_size`` transitions
and PPO's rollout buffer of ``ppo.n_steps * n_envs`` steps, in bytes as SB3's ``ReplayBuffer`` and
``RolloutBuffer`` (``stable_baselines3/common/buffers.py``) allocate them, against the physical memory.
NumPy allocates lazily: a buffer larger than the memory may be allocated and fail only as it fills,
hours into the run."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from puma_env.memory import physical_memory, size_text
from train.training.config import TrainConfig

FLOAT32 = 4  # bytes: the buffers' rewards, flags and values, and SAC's actions (SB3 casts float64 ones)


def buffer_need(config: TrainConfig, observation: spaces.Space, action: spaces.Space) -> tuple[str, int, int, str]:
    """The buffer's setting as a config names it, its rows, its bytes a row and what a row holds."""
    obs = int(np.prod(observation.shape)) * np.dtype(observation.dtype).itemsize
    act = int(np.prod(action.shape))
    if config.algorithm == "ppo":
        rows = config.ppo.n_steps * config.n_envs
        setting = f"ppo.n_steps * n_envs = {config.ppo.n_steps} * {config.n_envs} = {rows}"
        per_row = obs + act * np.dtype(action.dtype).itemsize + 6 * FLOAT32
        return setting, rows, per_row, "observation, action, reward, return, episode start, value, log-prob, advantage"
    rows = max(config.sac.buffer_size // config.n_envs, 1) * config.n_envs
    per_row = 2 * obs + act * FLOAT32 + 3 * FLOAT32
    return (
        f"sac.buffer_size = {config.sac.buffer_size}",
        rows,
        per_row,
        "observation, next one, action, reward, done, timeout",
    )


def check_buffer_memory(
    config: TrainConfig, observation: spaces.Space, action: spaces.Space, memory: int | None = None
) -> None:
    """``ValueError`` naming the setting when the run's buffer would take more than ``memory``
    (default: this machine's physical memory; unknown: not checked)."""
    memory = physical_memory() if memory is None else memory
    setting, rows, per_row, holds = buffer_need(config, observation, action)
    if memory is not None and rows * per_row > memory:
        kind = "rollout" if config.algorithm == "ppo" else "replay"
        raise ValueError(
            f"{setting}: the {kind} buffer would take {size_text(rows * per_row)} ({per_row} bytes a row: {holds}), "
            f"more than this machine's memory ({size_text(memory)}: {memory // per_row:,} rows at most)"
        )


def allocation_failed(config: TrainConfig, error: MemoryError) -> ValueError:
    """The ``ValueError`` for a ``MemoryError`` as SB3 allocated the model's buffer, naming its setting."""
    setting = (
        f"ppo.n_steps * n_envs = {config.ppo.n_steps} * {config.n_envs}"
        if config.algorithm == "ppo"
        else f"sac.buffer_size = {config.sac.buffer_size}"
    )
    return ValueError(f"{setting}: the model's buffer cannot be allocated ({error})")
