"""What the robot measures (``sensors``) and believes it is (``robot_model``): the observation's pose
entries through the robot's own kinematics or from a tracker; rewards and scores on the true tip."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest

import puma_env
from controllers import make_controller
from puma_env import kinematics
from puma_env.env import PumaTrackEnv
from puma_env.options import SENSORS
from puma_env.puma560 import PUMA560
from puma_env.vector import PumaTrackVectorEnv

POSE = slice(9, 12)  # tip pose entries of the observation (scale 5, 5, 1; positions about (0.6, 0.35))
TRACKER = "encoders+tracker"


def _episode(steps: int = 40, **kwargs):
    env = gym.make(puma_env.ENV_ID, trajectory="circle", **kwargs)
    obs, info = env.reset(seed=3)
    rows = [(obs, 0.0, info)]
    ctrl = make_controller("osc")
    ctrl.reset(env.unwrapped.trajectory)
    for _ in range(steps):
        tau = ctrl(info["time"], info["q"], info["dq"])
        obs, reward, _, _, info = env.step(tau / env.unwrapped.torque_limits)
        rows.append((obs, reward, info))
    env.close()
    return rows


def _observed_pose(obs: np.ndarray) -> np.ndarray:
    return np.array([obs[9] / 5 + 0.6, obs[10] / 5 + 0.35, obs[11]])


@pytest.mark.parametrize("noise", [0.0, 0.01])
def test_default_plant_every_sensor_sees_the_same(noise):
    """On the default plant the seed chain is the plant's: encoders and tracker give the same
    observations, rewards and info digit for digit, and the default is the encoders."""
    runs = [_episode(observation_noise_scale=noise, **kwargs) for kwargs in ({}, {"sensors": TRACKER})]
    for (obs_a, reward_a, info_a), (obs_b, reward_b, info_b) in zip(*runs, strict=True):
        np.testing.assert_array_equal(obs_a, obs_b)
        assert reward_a == reward_b
        assert info_a.keys() == info_b.keys()
        for key in info_a:
            np.testing.assert_array_equal(info_a[key], info_b[key])
        np.testing.assert_array_equal(info_a["x_measured"], info_a["x"])


def test_pumasim_encoders_see_the_tip_through_the_seed_chain():
    rows = _episode(plant="pumasim", observe_error_integral=True)
    worst = 0.0
    for obs, _, info in rows:
        seen = kinematics.forward(info["q"])  # the seed's chain at the measured q
        np.testing.assert_allclose(_observed_pose(obs), seen, atol=1e-12)
        np.testing.assert_allclose(info["x_measured"], seen, atol=1e-15)
        np.testing.assert_allclose(info["x"], kinematics.forward_puma(info["q"], PUMA560), atol=1e-12)
        pose_error = obs[24:27] / 50.0  # scale 50, unclipped here: the errors stay below 0.1 m
        np.testing.assert_allclose(pose_error[:2], (seen - info["x_desired"])[:2], atol=1e-12)
        worst = max(worst, float(np.linalg.norm(info["x_measured"][:2] - info["x"][:2])))
    assert worst > 1e-3  # the two views differ on this plant
    # The error integral sums the robot's view too: the seed-chain pose errors times dt.
    errors = [kinematics.forward(info["q"]) - info["x_desired"] for _, _, info in rows[1:]]
    integral = np.sum(errors, axis=0) * 0.01
    np.testing.assert_allclose(rows[-1][0][31:34], np.clip(1000 * integral, -5, 5), atol=1e-9)


def test_pumasim_tracker_sees_the_true_tip_and_rewards_do_not_depend_on_sensors():
    encoders, tracker = _episode(plant="pumasim"), _episode(plant="pumasim", sensors=TRACKER)
    for (_, reward_e, info_e), (obs_t, reward_t, info_t) in zip(encoders, tracker, strict=True):
        np.testing.assert_allclose(_observed_pose(obs_t), info_t["x"], atol=1e-12)
        np.testing.assert_array_equal(info_t["x_measured"], info_t["x"])
        assert reward_e == reward_t  # same actions (OSC on q), same plant: rewards are the true tip's
        np.testing.assert_array_equal(info_e["x"], info_t["x"])
    assert not np.allclose(encoders[-1][0][POSE], tracker[-1][0][POSE])


def test_robot_model_pumasim_on_pumasim_is_the_truth():
    rows = _episode(plant="pumasim", robot_model="pumasim", steps=5)
    for obs, _, info in rows:
        np.testing.assert_array_equal(info["x_measured"], info["x"])
        np.testing.assert_allclose(_observed_pose(obs), info["x"], atol=1e-12)


def test_vector_env_and_its_batch_views():
    envs = PumaTrackVectorEnv(num_envs=2, trajectory="circle", plant=["default", "pumasim"], robot_model="seed")
    _, info = envs.reset(seed=0)
    np.testing.assert_array_equal(info["x_measured"][0], info["x"][0])
    np.testing.assert_allclose(info["x_measured"][1], kinematics.forward(info["q"][1]), atol=1e-15)
    assert info["_x_measured"].all()
    envs.close()
    tracked = PumaTrackVectorEnv(num_envs=2, trajectory="circle", plant="pumasim", sensors=TRACKER)
    _, info = tracked.reset(seed=0)
    np.testing.assert_array_equal(info["x_measured"], info["x"])
    tracked.close()


def test_sb3_vec_env_takes_the_sensors():
    pytest.importorskip("stable_baselines3")
    from puma_env.sb3 import PumaTrackSB3VecEnv

    venv = PumaTrackSB3VecEnv(PumaTrackVectorEnv(num_envs=2, plant="pumasim", sensors=TRACKER))
    obs = venv.reset()
    np.testing.assert_allclose(_observed_pose(obs[0]), venv.reset_infos[0]["x"], atol=1e-12)
    venv.close()


class _Recorder:
    """A residual base that records the keywords it is called with."""

    def __init__(self) -> None:
        self.calls: list[dict] = []

    def reset(self, trajectories, env_ids=None) -> None:
        pass

    def __call__(self, t, q, dq, **tip):
        self.calls.append(tip)
        return np.zeros(np.shape(q))


@pytest.mark.parametrize("sensors", SENSORS)
def test_residual_base_gets_the_tracker_tip(sensors):
    base = _Recorder()
    env = PumaTrackEnv(plant="pumasim", sensors=sensors, action_mode="residual", residual_controller=base)
    _, info = env.reset(seed=0)
    env.step(np.zeros(3))
    if sensors == TRACKER:
        np.testing.assert_array_equal(base.calls[0]["tip_pose"], info["x"])
        np.testing.assert_array_equal(base.calls[0]["tip_velocity"], info["dx_measured"])
    else:
        assert base.calls == [{}]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"sensors": "tracker"}, "sensors must be one of ['encoders', 'encoders+tracker'], got 'tracker'"),
        ({"robot_model": "puma"}, "robot model must be one of ['seed', 'pumasim'] or a model file path"),
    ],
)
def test_bad_sensor_arguments(kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        PumaTrackEnv(**kwargs)


def test_docstring_sensor_table_matches_code():
    section = re.split(r"^\s*# ", PumaTrackEnv.__doc__.split("# Sensors\n")[1], flags=re.M)[0]
    rows = re.findall(r"^\s*\| ([\w+]+) \| [^|]+ \|", section, flags=re.M)
    assert tuple(r for r in rows if r != "sensors") == SENSORS
