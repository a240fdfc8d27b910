"""The env core at its edges: the start perturbation's draw, an unstable step on the path's last
step and in a batch of mixed plants, the randomized friction of every plant of a batch, and the
robot model's joint offsets in what the encoders report, a residual base's torques that are none."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from messages import exactly

from puma_env import kinematics
from puma_env.vector import PumaTrackVectorEnv


@pytest.fixture(autouse=True)
def _mujoco_log_here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory


def test_the_start_is_the_first_pose_moved_by_six_draws_q_then_dq():
    env = gym.make("PumaTrack-v0", trajectory="circle").unwrapped
    env.reset(seed=3)
    draws = np.random.default_rng(3).uniform(-1e-3, 1e-3, 6)  # reset_noise_scale 1e-3: the env's generator
    q0 = kinematics.inverse(env.trajectory.sample(0.0)[0], elbow="down")
    np.testing.assert_allclose(env.data.qpos - q0, draws[:3], rtol=0, atol=1e-15)
    np.testing.assert_allclose(env.data.qvel, draws[3:], rtol=0, atol=1e-15)


def test_an_unstable_last_step_terminates_and_is_not_also_truncated():
    env = PumaTrackVectorEnv(2, trajectory={"type": "circle", "turns": 0.02})  # 0.1 s: 10 steps
    env.reset(seed=0)
    last = int(env.core.max_steps[0])
    assert last == 10
    for _ in range(last - 1):
        env.step(np.zeros((2, 3)))
    env.core.plants.qvel[1] = 1e300
    _, _, terminated, truncated, _ = env.step(np.zeros((2, 3)))
    assert terminated.tolist() == [False, True] and truncated.tolist() == [True, False]  # never both


def test_an_unstable_env_of_a_mixed_batch_keeps_its_state_and_its_generator():
    env = PumaTrackVectorEnv(3, plant=["default", "pumasim", "default"], observation_noise_scale=0.01)
    env.reset(seed=0)
    env.step(np.zeros((3, 3)))
    env.core.plants.qvel[1] = 1e300
    before_qpos, before_rng = env.core.plants.qpos[1].copy(), env.core.rngs[1].bit_generator.state
    _, _, terminated, _, info = env.step(np.zeros((3, 3)))
    assert terminated.tolist() == [False, True, False]
    np.testing.assert_array_equal(env.core.plants.qpos[1], before_qpos)  # not MuJoCo's reset pose
    assert info["time"][1] == pytest.approx(info["time"][0] - 0.01)  # its time did not advance
    assert env.core.rngs[1].bit_generator.state == before_rng  # no observation noise drawn for it


@pytest.mark.parametrize("plants", [["default", "default"], ["default", "pumasim"]])
def test_a_friction_range_scales_every_plants_own_friction(plants):
    env = PumaTrackVectorEnv(2, plant=plants, friction_scale_range=(2.0, 2.0), inertia_scale_range=(1.2, 1.2))
    nominal = [(m.dof_damping.copy(), m.dof_frictionloss.copy()) for m in env.core.plants.models]
    env.reset(seed=0)
    for i, model in enumerate(env.core.plants.models):
        viscous, coulomb = nominal[i]
        np.testing.assert_allclose(model.dof_damping, 2.0 * viscous, rtol=1e-12)
        np.testing.assert_allclose(model.dof_frictionloss, 2.0 * coulomb, rtol=1e-12)
    assert np.isfinite(env.step(np.zeros((2, 3)))[0]).all()


def test_encoders_report_the_tip_through_the_robot_models_joint_offsets():
    env = gym.make("PumaTrack-v0", robot_model="pumasim")
    _, info = env.reset(seed=0)
    lengths, offsets = kinematics.puma_chain()
    assert np.any(offsets != 0.0)  # the course simulator's geometry: the offsets matter here
    np.testing.assert_allclose(info["x_measured"], kinematics.forward(info["q"] + offsets, lengths), rtol=0, atol=1e-12)


class _Gives:
    """A residual base controller whose torques are ``value``, whatever it is."""

    reset = staticmethod(lambda *args: None)

    def __init__(self, value):
        self.value = value

    def __call__(self, t, q, dq):
        return self.value


@pytest.mark.parametrize(
    ("value", "got"),
    [("abc", "got 'abc'"),  # before: NumPy's "could not convert string to float: 'abc'"
     ([1.0, 2.0], "got shape (2,)"),
     ([1.0, 2.0j, 0.0], "got [1.0, 2j, 0.0]")],  # before: its imaginary part dropped, with a warning
)  # fmt: skip
def test_a_base_torque_that_is_no_torques_names_residual_controller(value, got):
    env = gym.make("PumaTrack-v0", action_mode="residual", residual_controller=_Gives(value))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=exactly(f"residual_controller must return 3 joint torques [Nm], {got}")):
        env.step(np.zeros(3))
    vector = PumaTrackVectorEnv(num_envs=2, action_mode="residual", residual_controller=_Gives(value))
    vector.reset(seed=0)
    with pytest.raises(ValueError, match=exactly(f"residual_controller must return (2, 3) joint torques [Nm], {got}")):
        vector.step(np.zeros((2, 3)))
