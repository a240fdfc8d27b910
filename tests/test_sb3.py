"""The SB3 face (``puma_env.sb3``): an episode cut by time (its path's end, or the vector env's
``max_episode_steps``) ends and is reset in the same step, as SB3's ``DummyVecEnv`` does, and
``seed(s)`` seeds only the next reset."""

from __future__ import annotations

import numpy as np
import pytest

from puma_env.env import PumaTrackEnv
from puma_env.sb3 import PumaTrackSB3VecEnv
from puma_env.vector import PumaTrackVectorEnv

# 0.1 s steps: the 20 s blended_circles ends at step 200; the arm falls freely, never off track.
SHORT = {"frame_skip": 100, "max_position_error": 100.0}


def test_a_truncated_episode_is_done_keeps_its_last_observation_and_restarts_in_the_same_step():
    venv = PumaTrackSB3VecEnv(PumaTrackVectorEnv(num_envs=2, **SHORT))
    singles = [PumaTrackEnv(**SHORT) for _ in range(2)]  # env i is a single env seeded 0 + i
    venv.seed(0)
    venv.reset()
    for i, env in enumerate(singles):
        env.reset(seed=i)
    zeros = np.zeros((2, 3), np.float32)
    for _ in range(199):
        _, _, dones, _ = venv.step(zeros)
        ends = [env.step(zeros[i]) for i, env in enumerate(singles)]
        assert not dones.any() and not any(end[2] or end[3] for end in ends)
    obs, _, dones, infos = venv.step(zeros)
    ends = [env.step(zeros[i]) for i, env in enumerate(singles)]
    for i, (env, (last_obs, _, terminated, truncated, _)) in enumerate(zip(singles, ends, strict=True)):
        assert truncated and not terminated
        assert dones[i] and infos[i]["TimeLimit.truncated"] is True
        np.testing.assert_array_equal(infos[i]["terminal_observation"], last_obs)
        np.testing.assert_array_equal(obs[i], env.reset()[0])  # the next episode's first observation
        assert obs[i][30] == 1.0  # its time left: all of it
    _, _, dones, infos = venv.step(zeros)
    assert not dones.any()
    # One control step of 100 physics steps of 1 ms: their sum's rounding is about 1e-16 s.
    assert [info["time"] for info in infos] == [pytest.approx(venv.venv.dt, abs=1e-12)] * 2
    venv.close()


def test_a_seed_seeds_only_the_next_reset():
    venv = PumaTrackSB3VecEnv(PumaTrackVectorEnv(num_envs=2, trajectory="random"))
    venv.seed(5)
    first = venv.reset()
    second = venv.reset()  # the generators run on: other paths and starts
    assert not np.array_equal(first[0], second[0]) and not np.array_equal(first[1], second[1])
    venv.seed(5)
    np.testing.assert_array_equal(venv.reset(), first)
    venv.close()


@pytest.mark.parametrize(
    ("kwargs", "limit", "timed_out"),
    [(SHORT, 5, True), ({"frame_skip": 100}, 4, False)],
    ids=["cut", "terminated_on_the_k_th_step"],
)
def test_the_vector_envs_max_episode_steps_cuts_episodes_as_a_dummy_vec_env_of_time_limited_envs(
    kwargs, limit, timed_out
):
    # With 0.1 s steps and zero torques the arm falls off the path (0.3 m) on its 4th step: with a
    # limit of 4 that step is terminated and truncated, so it is done but not "TimeLimit.truncated".
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    import puma_env

    venv = PumaTrackSB3VecEnv(gym.make_vec(puma_env.ENV_ID, num_envs=2, max_episode_steps=limit, **kwargs))
    dummy = DummyVecEnv([lambda: gym.make(puma_env.ENV_ID, max_episode_steps=limit, **kwargs) for _ in range(2)])
    venv.seed(0)
    dummy.seed(0)
    np.testing.assert_array_equal(venv.reset(), dummy.reset())
    zeros = np.zeros((2, 3), np.float32)
    for step in range(1, 12):
        obs, reward, dones, infos = venv.step(zeros)
        expected = dummy.step(zeros)
        np.testing.assert_array_equal(obs, expected[0])
        np.testing.assert_array_equal(reward, expected[1])
        assert dones.tolist() == expected[2].tolist() == [step % limit == 0] * 2
        for info, other in zip(infos, expected[3], strict=True):
            assert info["TimeLimit.truncated"] == other["TimeLimit.truncated"] == (step % limit == 0 and timed_out)
            assert info["termination_reason"] == other["termination_reason"]
            if step % limit == 0:
                np.testing.assert_array_equal(info["terminal_observation"], other["terminal_observation"])
    venv.close()
    dummy.close()
