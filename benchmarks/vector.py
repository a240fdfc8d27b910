"""Vector envs: ``gym.make_vec`` sync and async with 1, 2 and 4 copies of ``PumaTrack-v0``, total env
steps per second, next to a plain single env measured in the same rounds."""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym

import puma_env
from benchmarks.config import BenchConfig
from benchmarks.physics import _env_block
from benchmarks.timing import interleaved, median_rate, random_actions

MODES = ("sync", "async")


def _vector_block(envs: gym.vector.VectorEnv, actions: Any):
    def block() -> float:
        step = envs.step
        t0 = time.perf_counter()
        for a in actions:
            step(a)  # sub-envs reset themselves at episode ends (next-step autoreset)
        return time.perf_counter() - t0

    return block


def vector(cfg: BenchConfig) -> dict[str, Any]:
    """Total steps per second per (mode, num_envs), the single env, and async(2) over the single env."""
    single = gym.make(puma_env.ENV_ID)
    space = single.action_space
    blocks = {"single": _env_block(single, random_actions(space.low, space.high, cfg.vector_steps, cfg.seed), cfg.seed)}
    opened = []
    for mode in MODES:
        for n in cfg.vector_num_envs:
            envs = gym.make_vec(puma_env.ENV_ID, num_envs=n, vectorization_mode=mode)
            envs.reset(seed=cfg.seed)
            opened.append(envs)
            low, high = envs.action_space.low, envs.action_space.high
            blocks[f"{mode}_{n}"] = _vector_block(envs, random_actions(low, high, cfg.vector_steps, cfg.seed))
    try:
        for block in blocks.values():  # warm-up (async: the workers' first steps)
            block()
        seconds = interleaved(blocks, cfg.vector_repeats)
    finally:
        for envs in opened:
            envs.close()
    rates: dict[str, Any] = {"single_steps_per_s": median_rate(cfg.vector_steps, seconds["single"])}
    for mode in MODES:
        rates[mode] = {str(n): median_rate(cfg.vector_steps * n, seconds[f"{mode}_{n}"]) for n in cfg.vector_num_envs}
    if 2 in cfg.vector_num_envs:
        rates["async2_over_single"] = rates["async"]["2"] / rates["single_steps_per_s"]
        if 1 in cfg.vector_num_envs:
            rates["async2_over_async1"] = rates["async"]["2"] / rates["async"]["1"]
    return rates
