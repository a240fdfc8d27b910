"""The native vector env and its SB3 face keep the contracts of Gymnasium's ``SyncVectorEnv`` and
SB3's ``DummyVecEnv`` of ``gym.make``'d envs: no step or frame before a reset."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from messages import exactly

import puma_env
from puma_env.sb3 import PumaTrackSB3VecEnv
from puma_env.vector import PumaTrackVectorEnv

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
