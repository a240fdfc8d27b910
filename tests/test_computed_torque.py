"""ComputedTorqueController and its InverseKinematicsPath: the damping term on the joint velocity
error, the chain's joint offsets, the whole turns into each joint's range, and a singular
configuration refused at reset."""

from __future__ import annotations

import numpy as np
import pytest
from stubs import Fixed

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
