"""The evaluation env of ``puma-train``: the validation episodes played side by side, one batch.

An evaluation plays ``n_eval_episodes`` episodes. They used to run one after the other on one env;
on ``ppo_torque``'s config an evaluation of its 6 validation paths took 9.9 s, one every 50k env
steps, about a quarter of a 14-minute PPO run (22 evaluations); side by side they take 4.6 s
(``python -m train.studies.eval_speed``). ``ValidationVecEnv`` plays them as the
envs of one native batch: ``seed(s)`` gives env i the random stream that one env seeded with s has
at the start of its episode i, so env i draws episode i's path, plant and start exactly as the one
env would, and SB3's ``evaluate_policy`` takes each env's first episode. The streams are taken
before any step: with observation or torque noise on, the noise is each env's own, and the
episodes are those of the noise-free stream (without noise, every episode equals the sequential
one's, up to the rounding of a batched forward pass of the policy).
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from gymnasium.utils import seeding

from puma_env.sb3 import PumaTrackSB3VecEnv
from puma_env.vector import PumaTrackVectorEnv


class ValidationVecEnv(PumaTrackSB3VecEnv):
    """``num_envs`` envs of ``PumaTrack-v0(**kwargs)`` that play the first ``num_envs`` episodes
    of one such env seeded with ``s`` (``seed(s)``), side by side."""

    def __init__(self, num_envs: int, kwargs: dict[str, Any], stream_kwargs: dict[str, Any]) -> None:
        super().__init__(PumaTrackVectorEnv(num_envs, **kwargs))
        # One env of the same task that draws the episode starts (its own residual controller).
        self._stream = PumaTrackVectorEnv(1, **stream_kwargs)
        self._starts: list[np.random.Generator] | None = None

    def seed(self, seed: int | None = None) -> list[int | None]:
        if seed is None:
            return super().seed(seed)
        core = self._stream.core
        core.rngs[0] = seeding.np_random(seed)[0]
        starts = []
        for _ in range(self.num_envs):
            starts.append(copy.deepcopy(core.rngs[0]))
            core.reset()  # the reset draws of one episode: path, plant, start
        self._starts = starts
        return [seed] * self.num_envs

    def reset(self) -> np.ndarray:
        if self._starts is not None:
            for i, rng in enumerate(self._starts):
                self.core.rngs[i] = rng
            self._starts = None
        return super().reset()

    def close(self) -> None:
        self._stream.close()
        super().close()
