"""The native vector env and its SB3 face keep the contracts of Gymnasium's ``SyncVectorEnv`` and
SB3's ``DummyVecEnv`` of ``gym.make``'d envs: no step or frame before a reset, and a time limit
that cuts the K-th step even when it terminates."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from messages import exactly

import puma_env
from puma_env.sb3 import PumaTrackSB3VecEnv
from puma_env.vector import PumaTrackVectorEnv

# 0.1 s steps: with zero torques the arm falls off the path (0.3 m) on the 4th step of each episode.
FALLING = {"frame_skip": 100}
NO_RESET = "Cannot call env.step() before calling env.reset()"


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_no_step_or_frame_before_a_reset(render_mode):
    # Before: both stepped an arm never reset (reward about 1, terminated) and drew it.
    size = {"width": 64, "height": 48} if render_mode else {}
    vec = gym.make_vec(puma_env.ENV_ID, num_envs=2, render_mode=render_mode, **size)
    sync = gym.make_vec(puma_env.ENV_ID, num_envs=2, vectorization_mode="sync", render_mode=render_mode, **size)
    zeros = np.zeros((2, 3), np.float32)
    for env in (vec, sync):
        with pytest.raises(ResetNeeded):
            env.step(zeros)
        with pytest.raises(ResetNeeded):
            env.render()
    with pytest.raises(ResetNeeded, match=exactly(f"{NO_RESET} (never reset: env 1)")):
        vec.reset(seed=0, options={"reset_mask": np.array([True, False])})
        vec.step(zeros)
    vec.reset(seed=0)
    assert not vec.step(zeros)[2].any()
    sb3 = PumaTrackSB3VecEnv(PumaTrackVectorEnv(num_envs=2, render_mode=render_mode, **size))
    with pytest.raises(ResetNeeded, match=exactly(NO_RESET)):
        sb3.step(zeros)
    sb3.step_async(zeros)
    with pytest.raises(ResetNeeded, match=exactly(NO_RESET)):
        sb3.step_wait()
    if render_mode:
        with pytest.raises(ResetNeeded):
            sb3.render()
    sb3.reset()
    assert not sb3.step(zeros)[2].any()
    for env in (vec, sync, sb3):
        env.close()


def test_a_k_th_step_that_terminates_is_truncated_too_as_timelimit_makes_it():
    # Before: the native env's K-th step terminated but was not truncated; SyncVectorEnv's TimeLimit
    # truncates every K-th step.
    native = gym.make_vec(puma_env.ENV_ID, num_envs=2, max_episode_steps=4, **FALLING)
    sync = gym.make_vec(puma_env.ENV_ID, num_envs=2, vectorization_mode="sync", max_episode_steps=4, **FALLING)
    np.testing.assert_allclose(native.reset(seed=0)[0], sync.reset(seed=0)[0], rtol=0, atol=1e-12)
    both = 0
    for _ in range(10):
        a, b = native.step(np.zeros((2, 3))), sync.step(np.zeros((2, 3)))
        np.testing.assert_allclose(a[0], b[0], rtol=0, atol=1e-12)
        assert a[2].tolist() == b[2].tolist() and a[3].tolist() == b[3].tolist()
        both += int((a[2] & a[3]).sum())
    assert both == 4  # steps 4 and 9 of each env
    native.close()
    sync.close()
