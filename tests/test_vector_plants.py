"""One vector env over different plants (payload, friction, torque noise, pumasim) and paths, and
the disabled autoreset that freezes an ended env: env i still equals its single env, step for step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import puma_env
from controllers import make_controller, torques_to_action
from puma_env.trajectories import check_feasible
from puma_env.vector import PumaTrackVectorEnv

# Env i's plant and path: what one puma-eval batch holds.
PLANTS = (
    {"trajectory": "blended_circles"},
    {"trajectory": "circle", "payload": 1.0},
    {"trajectory": "blended_circles", "friction_scale": 1.5},
    {"trajectory": "square", "torque_noise_scale": 0.02},
    {"trajectory": "blended_circles", "plant": "pumasim"},
    {"trajectory": "circle", "plant": "pumasim", "payload": 0.5, "torque_noise_scale": 0.01},
)


def columns(rows: tuple[dict, ...]) -> dict[str, list]:
    """The per-env lists of the vector env's arguments for ``rows`` (defaults filled in)."""
    defaults = {"trajectory": "blended_circles", "payload": 0.0, "friction_scale": 1.0, "torque_noise_scale": 0.0,
                "plant": "default"}  # fmt: skip
    return {key: [row.get(key, default) for row in rows] for key, default in defaults.items()}


def assert_rows_equal(single: tuple, batch: tuple, i: int) -> None:
    obs, reward, terminated, truncated, info = single
    np.testing.assert_array_equal(batch[0][i], obs)
    assert batch[1][i] == reward and (batch[2][i], batch[3][i]) == (terminated, truncated)
    for key, value in info.items():
        if key == "termination_reason":
            assert batch[4][key][i] == value
        else:
            np.testing.assert_array_equal(batch[4][key][i], value, err_msg=key)


@pytest.mark.parametrize("mode", ["next_step", "disabled"])
def test_env_i_of_a_mixed_batch_equals_its_single_env(mode):
    n = len(PLANTS)
    vec = PumaTrackVectorEnv(num_envs=n, observation_noise_scale=0.01, autoreset_mode=mode, **columns(PLANTS))
    singles = [gym.make(puma_env.ENV_ID, observation_noise_scale=0.01, **row) for row in PLANTS]
    b_obs, b_info = vec.reset(seed=[100 + i for i in range(n)])
    no = np.zeros(n, dtype=bool)
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=100 + i)
        assert_rows_equal((obs, 0.0, False, False, info), (b_obs, np.zeros(n), no, no, b_info), i)
    rng = np.random.default_rng(3)
    ended = np.zeros(n, dtype=bool)
    for _ in range(40):  # the arm sags off the circle with a payload: that env ends early
        action = rng.uniform(-0.05, 0.05, (n, 3)).astype(np.float32)
        batch = vec.step(action)
        for i in np.flatnonzero(~ended):
            assert_rows_equal(singles[i].step(action[i]), batch, i)
        ended |= batch[2] | batch[3]
    assert 0 < ended.sum() < n  # both kinds of env were compared
    vec.close()


def test_the_pumasim_rows_observe_their_own_geometry():
    vec = PumaTrackVectorEnv(num_envs=2, plant=["default", "pumasim"], reset_noise_scale=0.0)
    _, info = vec.reset(seed=0)
    # Both start on the path's first point, by inverse kinematics on their own chains.
    np.testing.assert_allclose(info["x"], info["x_desired"], atol=1e-12)
    assert not np.allclose(info["q"][0], info["q"][1], atol=1e-3)
    vec.close()


def test_a_frozen_env_costs_no_physics_and_repeats_its_last_step():
    vec = PumaTrackVectorEnv(num_envs=2, trajectory=["circle", "blended_circles"], autoreset_mode="disabled")
    assert vec.metadata["autoreset_mode"] is AutoresetMode.DISABLED
    obs, info = vec.reset(seed=0)
    osc = make_controller("osc")
    osc.reset(vec.trajectories)
    for _ in range(500):  # the circle's 5 s
        action = torques_to_action(osc(info["time"], info["q"], info["dq"]), vec.torque_limits)
        obs, reward, terminated, truncated, info = vec.step(action)
    assert truncated[0] and not truncated[1] and not terminated.any()
    state, steps = vec.core.plants.state[0].copy(), vec.core.steps.copy()
    last_obs, last_time = obs[0].copy(), info["time"][0]
    for _ in range(3):
        obs, reward, terminated, truncated, info = vec.step(np.ones((2, 3), np.float32))
        np.testing.assert_array_equal(vec.core.plants.state[0], state)
        np.testing.assert_array_equal(obs[0], last_obs)
        assert reward[0] == 0.0 and truncated[0] and not terminated[0] and info["time"][0] == last_time
        assert not info["_time"][0] and info["_time"][1]
    assert vec.core.steps[0] == steps[0] and vec.core.steps[1] == steps[1] + 3
    obs, info = vec.reset(options={"reset_mask": np.array([True, False])})
    assert info["time"][0] == 0.0
    obs, reward, terminated, truncated, info = vec.step(np.zeros((2, 3), np.float32))
    assert not truncated[0] and info["_time"][0] and info["time"][0] > 0.0
    vec.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"payload": [0.0, -1.0]}, "payload must be a finite number >= 0, got -1.0 (env 1)"),
        ({"friction_scale": [1.0, float("nan")]}, "friction_scale must be a finite number >= 0, got nan (env 1)"),
        ({"torque_noise_scale": [0.0, 0.1, 0.2]}, "torque_noise_scale: a sequence must have num_envs=2 entries, got 3"),
        ({"plant": ["default", "puma"]}, "plant must be one of ['default', 'pumasim'], got 'puma' (env 1)"),
        (
            {"autoreset_mode": "same_step"},
            "autoreset_mode must be one of 'next_step', 'disabled' (or the AutoresetMode), got 'same_step'",
        ),
    ],
)
def test_bad_per_env_plants_are_refused_naming_the_env(kwargs, message):
    import re

    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        PumaTrackVectorEnv(num_envs=2, **kwargs)


def test_a_randomized_single_env_draws_the_paths_of_env_0_of_the_vector_env():
    # Before: the single env checked each sampled path on the last episode's randomized plant, the
    # vector env on the plant before randomization, so the two drew other paths from one seed.
    kwargs = {"trajectory": "random", "payload_range": (0.0, 25.0), "reset_noise_scale": 0.0}
    single = gym.make(puma_env.ENV_ID, **kwargs).unwrapped
    vector = PumaTrackVectorEnv(num_envs=1, **kwargs)
    single.reset(seed=3)
    vector.reset(seed=3)
    for _ in range(12):  # episodes: each draws a path and a payload from the env's generator
        assert single.trajectory.duration == vector.trajectories[0].duration
        np.testing.assert_array_equal(single.core.payload, vector.core.payload)
        single.reset()
        vector.reset()


def test_each_env_draws_its_paths_feasible_on_its_own_plant():
    # 20 kg at env 1's tip: nearly every path feasible on env 0's bare arm needs more than its torque limits.
    vec = PumaTrackVectorEnv(num_envs=2, trajectory="random", payload=[0.0, 20.0])
    vec.reset(seed=0)
    for _ in range(5):
        for path, model in zip(vec.trajectories, vec.core.models, strict=True):
            check_feasible(path, model).raise_if_infeasible()
        vec.reset()
    vec.close()
