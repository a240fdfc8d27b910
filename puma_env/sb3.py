"""Stable-Baselines3's ``VecEnv`` over the native batch: SB3 trains on N envs stepped as one.

    from puma_env.sb3 import PumaTrackSB3VecEnv
    venv = PumaTrackSB3VecEnv(PumaTrackVectorEnv(num_envs=8))
    model = SAC("MlpPolicy", VecMonitor(venv))

SB3's conventions, as its ``DummyVecEnv`` keeps them: an env whose episode ends is reset in the
same step; its last observation is ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]`` says whether the episode was cut by time (its path's end, or
the vector env's ``max_episode_steps``); ``seed(s)`` seeds
env i with s + i at the next ``reset()`` (without it, env i's generator is drawn from the vector
env's ``np_random``); ``step`` before a ``reset()`` raises Gymnasium's ``ResetNeeded``. Env i then
equals a ``DummyVecEnv`` of single ``PumaTrack-v0`` envs, step for step, and ``get_attr`` gives
env i's value of an attribute as such an env has it (``ENV_ATTRIBUTES``).
With ``PumaTrackVectorEnv(..., render_mode="rgb_array")``, ``render()`` tiles the envs' frames,
as SB3's ``VecVideoRecorder`` expects, at the vector env's ``metadata["render_fps"]``. Requires
stable-baselines3 (the ``rl`` extra).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import fields
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from puma_env.env import env_infos
from puma_env.options import EnvOptions
from puma_env.validation import check_reset_options, check_whole
from puma_env.vector import PumaTrackVectorEnv


def face_metadata(venv: PumaTrackVectorEnv) -> dict[str, Any]:
    """The SB3 face's metadata: the vector env's render modes and rate (its autoreset is not used)."""
    return {key: venv.metadata[key] for key in ("render_modes", "render_fps")}


EnvAttribute = Callable[[PumaTrackVectorEnv, int], Any]  # (vector env, i) -> env i's value


def _of_plant(name: str) -> EnvAttribute:
    return lambda venv, i: getattr(venv.env_plants[i], name)


def _of_batch(name: str) -> EnvAttribute:
    return lambda venv, i: getattr(venv, name)


def _of_options(name: str) -> EnvAttribute:
    return lambda venv, i: getattr(venv.options, name)


# Env i's value of each attribute a single env of the batch has, as ``get_attr`` gives it: its own
# (its generator, spec, path, plant) or the batch's (spaces, render mode and rate, arguments).
ENV_ATTRIBUTES: dict[str, EnvAttribute] = {
    "np_random": PumaTrackVectorEnv.env_np_random,
    "np_random_seed": PumaTrackVectorEnv.env_np_random_seed,
    "spec": PumaTrackVectorEnv.env_spec,
    "trajectory": lambda venv, i: venv.core.trajectories[i],
    "model": lambda venv, i: venv.core.models[i],
    **{name: _of_plant(name) for name in ("plant", "payload", "friction_scale", "torque_noise_scale")},
    "observation_space": lambda venv, i: venv.single_observation_space,
    "action_space": lambda venv, i: venv.single_action_space,
    "metadata": lambda venv, i: face_metadata(venv),
    **{name: _of_batch(name) for name in ("render_mode", "dt", "frame_skip", "torque_limits", "options")},
    **{field.name: _of_options(field.name) for field in fields(EnvOptions)},
}


class PumaTrackSB3VecEnv(VecEnv):
    """SB3 face of a ``PumaTrackVectorEnv`` (its batch and arguments; its autoreset is not used):
    ``PumaTrackSB3VecEnv(PumaTrackVectorEnv(num_envs=8))`` trains SB3 on 8 envs stepped as one.
    Resets and ``infos`` follow SB3's ``DummyVecEnv``: the module doc (``help(puma_env.sb3)``)."""

    def __init__(self, vector_env: PumaTrackVectorEnv) -> None:
        venv = getattr(vector_env, "unwrapped", vector_env)
        if not isinstance(venv, PumaTrackVectorEnv):
            raise ValueError(f"PumaTrackSB3VecEnv wraps a PumaTrackVectorEnv, got {type(vector_env).__name__}")
        if venv is not vector_env:  # it steps venv.core: a Gymnasium wrapper's changes would be lost unseen
            wrappers, env = [], vector_env
            while env is not venv:
                wrappers.append(type(env).__name__)
                env = env.env
            raise ValueError(
                "PumaTrackSB3VecEnv steps the PumaTrackVectorEnv itself, so it would skip the wrappers around it "
                f"({', '.join(wrappers)}): pass the bare vector env and wrap the SB3 face (SB3's VecEnvWrapper) instead"
            )
        self.venv = venv
        self.core = venv.core
        self._actions: np.ndarray | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.metadata = face_metadata(venv)  # as DummyVecEnv copies its env's

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """SB3's ``VecEnv.seed``: env i gets ``seed + i`` at the next reset; refused here, not then."""
        return super().seed(None if seed is None else check_whole("seed", seed, minimum=0))

    def reset(self) -> np.ndarray:
        for options in self._options:  # as the single env: it reads none, and a key given is a mistake
            check_reset_options(options, ())
        self.venv.seed_envs(self._seeds)
        obs, info = self.core.reset()
        self.reset_infos = env_infos(info)
        self._reset_seeds()
        self._reset_options()
        return obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async(actions)")
        obs, reward, terminated, truncated, info = self.core.step(self._actions)
        truncated = self.venv.time_limited(terminated, truncated)
        self._actions = None
        obs = obs.copy()
        dones = terminated | truncated
        infos = env_infos(info)
        for env_info, timed_out in zip(infos, (truncated & ~terminated).tolist(), strict=True):
            env_info["TimeLimit.truncated"] = timed_out
        ended = np.flatnonzero(dones)
        if ended.size:
            for i in ended.tolist():
                infos[i]["terminal_observation"] = obs[i].copy()
            obs[ended], reset_info = self.core.reset(ended)
            for i, env_info in zip(ended.tolist(), env_infos(reset_info), strict=True):
                self.reset_infos[i] = env_info
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    # --- attributes: each env's own, or the vector env's shared arguments -----------------------

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Env i's value of ``attr_name`` for each env i of ``indices``, as a ``DummyVecEnv`` of single
        envs gives it (``ENV_ATTRIBUTES``); an attribute not there raises ``AttributeError``."""
        if attr_name not in ENV_ATTRIBUTES:
            names = ", ".join(ENV_ATTRIBUTES)
            raise AttributeError(f"the envs of a PumaTrackSB3VecEnv have no attribute {attr_name!r}; per env: {names}")
        return [ENV_ATTRIBUTES[attr_name](self.venv, i) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(f"the envs of a PumaTrackSB3VecEnv share their arguments; cannot set {attr_name!r}")

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any):
        raise AttributeError(f"PumaTrackSB3VecEnv has no per-env methods (asked for {method_name!r})")

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One rgb_array frame per env with ``render_mode="rgb_array"`` (SB3's ``render()`` tiles
        them, and ``VecVideoRecorder`` films that), else None per env."""
        if self.venv.render_mode != "rgb_array":
            return [None for _ in range(self.num_envs)]
        return list(self.venv.render())
