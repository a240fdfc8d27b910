"""ComputedTorqueController and its InverseKinematicsPath: the damping term on the joint velocity
error, the chain's joint offsets, the whole turns into each joint's range, and a singular
configuration refused at reset; the law against the inverse dynamics of the path's joint trajectory."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
from stubs import Fixed

import puma_env
from controllers import ComputedTorqueController, make_controller
from controllers.computed_torque import InverseKinematicsPath
from puma_env import kinematics
from puma_env.model import joint_ranges

Q_TARGET = np.array([1.3, 0.9, -1.0])


def test_a_joint_velocity_error_is_damped_by_kv_through_the_mass_matrix():
    ctrl = make_controller("computed_torque")
    ctrl.reset(Fixed(tuple(kinematics.forward(Q_TARGET).tolist())))
    dq = np.array([0.1, -0.2, 0.3])  # q on the path at rest there: only the velocity is off
    mass, bias = ctrl.nominal.dynamics(Q_TARGET, dq)
    expected = mass @ (-np.array(ctrl.config.kv) * dq) + bias + ctrl.nominal.friction(dq)
    np.testing.assert_allclose(ctrl(0.5, Q_TARGET, dq), expected, rtol=1e-9, atol=1e-9)


def test_the_joint_trajectory_is_the_chains_angles_less_its_offsets():
    offsets = np.array([0.1, -0.2, 0.05])
    path = Fixed(tuple(kinematics.forward(Q_TARGET).tolist()))
    q_d = InverseKinematicsPath(path, "down", None, offsets).sample(0.5)[0]
    np.testing.assert_allclose(q_d, Q_TARGET - offsets, atol=1e-12)


def test_each_joint_angle_is_moved_by_whole_turns_to_the_one_nearest_its_ranges_middle():
    ranges = joint_ranges()
    ranges[0] = (Q_TARGET[0] + 4.0, Q_TARGET[0] + 7.0)  # joint 1's range a turn up: q1 + 2 pi lies in it
    path = Fixed(tuple(kinematics.forward(Q_TARGET).tolist()))
    q_d = InverseKinematicsPath(path, "down", None, None, ranges).sample(np.array([0.0, 0.5]))[0]
    np.testing.assert_allclose(q_d, [Q_TARGET + np.array([2 * np.pi, 0.0, 0.0])] * 2, atol=1e-12)


def test_a_path_through_a_singular_configuration_is_refused_at_reset():
    folded = kinematics.forward(np.array([0.3, -np.pi / 2, 0.2]))  # the forearm folded back: det J = 0
    ctrl = ComputedTorqueController()
    with pytest.raises(ValueError, match=r"singular configuration at t = 0\.000 s"):
        ctrl.reset(Fixed(tuple(folded.tolist())))


def test_computed_torque_on_the_path_is_the_inverse_dynamics_of_its_joint_trajectory():
    ctrl = make_controller("computed_torque")
    env = gym.make(puma_env.ENV_ID, trajectory="blended_circles")
    env.reset(seed=0)
    path = env.unwrapped.trajectory
    env.close()
    ctrl.reset(path)
    t = 1.234
    q_d, dq_d, ddq_d = ctrl._batch.tracked[0].sample(t)
    x_d, dx_d, ddx_d = path.sample(t)
    np.testing.assert_allclose(kinematics.forward(q_d), x_d, atol=1e-12)
    np.testing.assert_allclose(kinematics.jacobian(q_d) @ dq_d, dx_d, atol=1e-12)
    jdot_dq = kinematics.jacobian_dot(q_d, dq_d) @ dq_d
    np.testing.assert_allclose(kinematics.jacobian(q_d) @ ddq_d + jdot_dq, ddx_d, atol=1e-10)
    mass, bias = ctrl.nominal.dynamics(q_d, dq_d)
    expected = mass @ ddq_d + bias + ctrl.nominal.friction(dq_d)
    np.testing.assert_allclose(ctrl(t, q_d, dq_d), expected, rtol=1e-12, atol=1e-9)
    error = np.array([1e-3, -2e-3, 3e-3])
    kicked = ctrl(t, q_d - error, dq_d)
    mass, bias = ctrl.nominal.dynamics(q_d - error, dq_d)
    expected = mass @ (ddq_d + np.array(ctrl.config.kp) * error) + bias + ctrl.nominal.friction(dq_d)
    np.testing.assert_allclose(kicked, expected, rtol=1e-12, atol=1e-9)
    assert isinstance(ctrl, ComputedTorqueController)


def test_computed_torque_takes_the_inverse_kinematics_turn_inside_each_joint_range():
    pose = kinematics.forward(Q_TARGET) + np.array([0.0, 0.0, 2 * np.pi])  # alpha a turn on
    np.testing.assert_allclose(kinematics.inverse(pose), Q_TARGET, atol=1e-12)  # q3 within [-pi, pi), not 2 pi off
    ctrl = make_controller("computed_torque")
    ctrl.reset(Fixed(tuple(pose.tolist())))
    q_d = ctrl.joint_trajectory.sample(np.array([0.25, 0.5]))[0]
    np.testing.assert_allclose(q_d, [Q_TARGET, Q_TARGET], atol=1e-12)
    ranges = joint_ranges()
    assert np.all((ranges[:, 0] <= q_d) & (q_d <= ranges[:, 1]))


def test_computed_torque_drives_a_joint_error_over_pi_the_way_inside_the_range():
    ctrl = make_controller("computed_torque")
    ctrl.reset(Fixed(tuple(kinematics.forward(Q_TARGET).tolist())))
    q = np.array([-2.0, *Q_TARGET[1:]])  # joint 1 near its lower limit (-2.1), 3.3 rad (over pi) below q_d
    tau = ctrl(0.5, q, np.zeros(3))
    assert tau[0] > 0  # up through the range towards q_d, not down into the limit (a wrapped error's way)


def test_computed_torque_samples_a_tabulated_path_once_at_reset(monkeypatch):
    from puma_env.trajectories.tabulated import TabulatedTrajectory

    env = gym.make(puma_env.ENV_ID, trajectory="circle")
    env.reset(seed=0)
    path = env.unwrapped.trajectory
    env.close()
    times = np.add.accumulate(np.full(120, 0.01)) - 0.01  # instants as a physics clock sums them
    sampled, sample = [], InverseKinematicsPath.sample
    monkeypatch.setattr(InverseKinematicsPath, "sample", lambda self, t: sampled.append(np.size(t)) or sample(self, t))
    ctrl = make_controller("computed_torque")
    ctrl.reset(TabulatedTrajectory(path, times))
    assert len(sampled) == 1  # the reach check's grid and the instants in one call
    tracked = ctrl._batch.tracked[0]
    assert isinstance(tracked, TabulatedTrajectory)
    for column, alone in zip(tracked.table, sample(tracked.trajectory, times), strict=True):
        np.testing.assert_array_equal(column, alone)  # the digits of sampling the instants alone


@pytest.mark.parametrize("name", ["computed_torque", "spline_pd"])
def test_a_batch_tells_the_joint_trajectories_it_tracks(name):
    # Before: computed torque had joint_trajectory alone, whose batch error pointed to .trajectories.
    from puma_env.trajectories import preset

    ctrl = make_controller(name)
    ctrl.reset([preset("circle"), preset("blended_circles")])
    tracked = ctrl.joint_trajectories
    assert len(tracked) == 2 and all(t.space == "joint" for t in tracked)
    q_d = tracked[1].sample(1.0)[0]
    np.testing.assert_allclose(kinematics.forward(q_d), preset("blended_circles").sample(1.0)[0], atol=1e-6)
    with pytest.raises(ValueError, match=r"runs 2 envs; use \.joint_trajectories$"):
        _ = ctrl.joint_trajectory


@pytest.mark.parametrize("name", ["computed_torque", "spline_pd"])
def test_a_path_whose_joint_angles_leave_a_range_on_the_chosen_branch_is_refused_at_reset(name):
    # Before: accepted; on the elbow-up branch the circle's q2 runs to 3.64 rad (range [-1.4, 2.4]),
    # and the arm ran into its joint limit until the episode ended on its position error.
    ctrl = make_controller(name, overrides={"elbow": "up"})
    held = Fixed(tuple(kinematics.forward(np.array([0.3, 2.0, -1.0])).tolist()))  # q2 = 2.0: elbow up, in range
    ctrl.reset(held)
    with pytest.raises(ValueError) as refused:
        ctrl.reset(puma_env.trajectories.preset("circle"))
    assert re.fullmatch(
        r"the path on the elbow-up branch: joint 2 leaves its range \[-1\.4000, 2\.4000\] rad at t=0\.94 to 4\.54 s "
        r"\(36\d of 50\d samples, every 0\.01 s\), the worst at t=2\.[67]\d s: "
        r"q2 = 3\.64\d\d rad, 1\.24\d\d rad above the range",
        str(refused.value),
    ), refused.value
    assert ctrl.trajectory is held  # the refused path left the batch as it was
    make_controller(name).reset(puma_env.trajectories.preset("circle"))  # the lab's branch, elbow down: in range
