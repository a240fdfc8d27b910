"""SAC training speed: SB3 SAC with its default hyperparameters (only ``learning_starts`` small) on
``PumaTrack-v0`` and on ``Reacher-v5``, one torch thread, in paired rounds.

Each env first has one untimed warm-up run (a tenth of the learning phase: torch's kernels, the
env's first calls); then ``sac_rounds`` rounds of one run per env, the order rotating from round to
round (``benchmarks.timing.interleaved``), so that neither env always runs first.
``steps_per_s`` is over the whole run; ``learning_steps_per_s`` only over the steps after
``learning_starts`` (one gradient step per env step, SAC's default), which is what a long training
run sees. ``ratio_pumatrack_over_reacher`` is the median of the per-round ratios of the two learning
rates, with their range (``ratio_pumatrack_over_reacher_range``) printed beside it.
``env_share`` = learning steps/s x the env's own time per step (from the env
benchmark): the fraction of training time spent stepping the env, i.e. whether the env or the
learner bounds the rate. ``gradient_steps_per_s``: the learner alone (``model.train`` on a buffer filled with
``learning_starts`` random steps, no env), interleaved between the two envs; its ratio is what the
networks' input sizes (PumaTrack: 31 observations + 3 actions, Reacher: 10 + 2) cost by themselves.
"""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np

import puma_env
from benchmarks.config import BenchConfig
from benchmarks.timing import interleaved, median_rate, median_ratio

ENVS = (("pumatrack", puma_env.ENV_ID), ("reacher", "Reacher-v5"))


def _quiet_sac(env_id: str, cfg: BenchConfig) -> Any:
    """SB3's SAC with its defaults (``learning_starts`` from ``cfg``) and a logger that writes
    nothing: without one, every ``learn`` makes an empty folder ``SB3-<time>`` in the temp dir."""
    from stable_baselines3 import SAC
    from stable_baselines3.common.logger import Logger

    env = gym.make(env_id)
    model = SAC("MlpPolicy", env, learning_starts=cfg.sac_learning_starts, seed=cfg.seed, device="cpu", verbose=0)
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def _run(env_id: str, cfg: BenchConfig, total_steps: int) -> dict[str, float]:
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    class LearningStart(BaseCallback):
        """Notes the time at which the first gradient step is about to happen."""

        def __init__(self, learning_starts: int) -> None:
            super().__init__()
            self.learning_starts = learning_starts
            self.t_learn = float("nan")

        def _on_step(self) -> bool:
            if self.num_timesteps == self.learning_starts:
                self.t_learn = time.perf_counter()
            return True

    torch.set_num_threads(1)
    model = _quiet_sac(env_id, cfg)
    callback = LearningStart(cfg.sac_learning_starts)
    t0 = time.perf_counter()
    model.learn(total_timesteps=total_steps, callback=callback)
    t1 = time.perf_counter()
    model.get_env().close()
    return {
        "steps_per_s": total_steps / (t1 - t0),
        "learning_steps_per_s": (total_steps - cfg.sac_learning_starts) / (t1 - callback.t_learn),
    }


def _learner_block(env_id: str, cfg: BenchConfig, gradient_steps: int):
    import torch

    torch.set_num_threads(1)
    model = _quiet_sac(env_id, cfg)
    model.learn(total_timesteps=cfg.sac_learning_starts)  # fills the buffer, no gradient step yet

    def block() -> float:
        t0 = time.perf_counter()
        model.train(gradient_steps=gradient_steps, batch_size=model.batch_size)
        return time.perf_counter() - t0

    return block


def training(cfg: BenchConfig) -> dict[str, Any]:
    """SAC steps/s per env (medians over ``cfg.sac_rounds`` paired rounds, after a warm-up run of
    each) and PumaTrack over Reacher (the median of the per-round ratios, and their range)."""
    rounds = cfg.sac_rounds
    learning = cfg.sac_total_steps - cfg.sac_learning_starts
    for _, env_id in ENVS:  # warm-up
        _run(env_id, cfg, cfg.sac_learning_starts + max(1, learning // 10))
    per_env: dict[str, list[dict[str, float]]] = {name: [] for name, _ in ENVS}

    def block(name: str, env_id: str):
        def timed_run() -> float:
            per_env[name].append(_run(env_id, cfg, cfg.sac_total_steps))
            return 1.0 / per_env[name][-1]["learning_steps_per_s"]  # seconds per learning step

        return timed_run

    seconds_per_step = interleaved({name: block(name, env_id) for name, env_id in ENVS}, rounds)
    out: dict[str, Any] = {
        "total_timesteps": cfg.sac_total_steps,
        "learning_starts": cfg.sac_learning_starts,
        "rounds": rounds,
    }
    for name, _ in ENVS:
        for key in ("steps_per_s", "learning_steps_per_s"):
            out[f"{name}_{key}"] = float(np.median([r[key] for r in per_env[name]]))
    ratios = [r / p for p, r in zip(seconds_per_step["pumatrack"], seconds_per_step["reacher"], strict=True)]
    out["ratio_pumatrack_over_reacher"] = float(np.median(ratios))
    out["ratio_pumatrack_over_reacher_range"] = [min(ratios), max(ratios)]
    out["ratio_pumatrack_over_reacher_rounds"] = ratios
    gradient_steps = max(10, (cfg.sac_total_steps - cfg.sac_learning_starts) // 10)
    blocks = {name: _learner_block(env_id, cfg, gradient_steps) for name, env_id in ENVS}
    for block in blocks.values():
        block()  # warm-up
    seconds = interleaved(blocks, max(1, cfg.repeats // 2))
    for name, _ in ENVS:
        out[f"{name}_gradient_steps_per_s"] = median_rate(gradient_steps, seconds[name])
    out["gradient_ratio_pumatrack_over_reacher"] = median_ratio(seconds["reacher"], seconds["pumatrack"])
    return out


if __name__ == "__main__":  # its sections alone, as python -m benchmarks --only training
    from benchmarks.__main__ import run_sections_alone

    raise SystemExit(run_sections_alone(("training",)))
