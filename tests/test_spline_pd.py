"""Joint splines with PD: the B2c move, the law on a joint trajectory, task paths as joint
splines, and the default gains' stability at 100 Hz."""

from __future__ import annotations

import math

import numpy as np
import pytest
from controller_references import closed_loop, mujoco_terms, rms
from messages import exactly

from controllers import JointSplineController, NominalModel, SplinePDConfig, task_to_joint_spline
from puma_env import kinematics
from puma_env.model import torque_limits
from puma_env.trajectories import APPROACH_CONFIGURATION, B1_POINTS, min_duration_spline, preset, via_point_spline


def test_spline_pd_ends_the_b2c_move_on_the_goal():
    ctrl = JointSplineController.for_move(np.zeros(3), APPROACH_CONFIGURATION)
    move = ctrl.joint_trajectory
    assert move.duration == pytest.approx(min_duration_spline(np.zeros(3), APPROACH_CONFIGURATION).duration)
    errors, saturated, qs = closed_loop(ctrl, move, move.duration + 1.0, np.zeros(3))
    assert saturated == 0
    assert np.abs(qs[-1] - np.array(APPROACH_CONFIGURATION)).max() < 1e-3  # within 1 mrad after the hold
    assert errors[-1] < 1e-3


def test_spline_pd_law_on_a_joint_trajectory():
    trajectory = via_point_spline(
        [(0.0, 0.0, 0.0), (-math.pi / 4, math.pi / 2, 0.0), (-math.pi / 2, math.pi / 4, 0.0)], [0.0, 2.5, 5.0]
    )
    config = SplinePDConfig()
    ctrl = JointSplineController(config)
    ctrl.reset(trajectory)
    assert ctrl.joint_trajectory is trajectory
    qd, dqd, _ = trajectory.sample(1.2)
    q, dq = qd + np.array([2e-3, -1e-3, 3e-3]), dqd + np.array([0.01, -0.02, 0.03])
    gravity = mujoco_terms(q, np.zeros(3))[1]
    expected = -np.array(config.kp) * (q - qd) - np.array(config.kv) * (dq - dqd) + gravity
    assert np.all(np.abs(expected) < torque_limits())
    np.testing.assert_allclose(ctrl(1.2, q, dq), expected, rtol=1e-12, atol=1e-10)


def test_task_path_to_joint_spline_and_tracking(circles):
    spline = task_to_joint_spline(circles, knot_spacing=0.1)
    assert len(spline.segments) == 200
    knots = np.linspace(0.0, circles.duration, 201)
    q, dq, _ = spline.sample(knots)
    poses, velocities, _ = circles.sample(knots)
    np.testing.assert_allclose(q, kinematics.inverse(poses), atol=1e-12)  # knots on the IK, elbow down
    np.testing.assert_allclose(np.einsum("nij,nj->ni", kinematics.jacobian(q), dq), velocities, atol=1e-12)
    between = np.linspace(0.05, 19.95, 200)
    assert np.abs(spline.sample(between)[0] - kinematics.inverse(circles.sample(between)[0])).max() < 1e-4
    with pytest.raises(ValueError, match=exactly("knot_spacing must be a finite number > 0 [s], got 0.0")):
        task_to_joint_spline(circles, knot_spacing=0.0)
    q0 = kinematics.inverse(circles.sample(0.0)[0])
    errors, saturated, _ = closed_loop(JointSplineController(), circles, 5.0, q0)
    assert rms(errors) < 1e-3 and saturated == 0


def zoh_transition(mass: np.ndarray, viscous: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretization of M ddq = -D dq + u with u held for dt (scaling and squaring)."""
    a = np.zeros((9, 9))
    a[:3, 3:6] = np.eye(3)
    a[3:6, 3:6] = -np.linalg.solve(mass, np.diag(viscous))
    a[3:6, 6:] = np.linalg.inv(mass)
    a *= dt / 2**10
    e, term = np.eye(9), np.eye(9)
    for k in range(1, 16):
        term = term @ a / k
        e = e + term
    for _ in range(10):
        e = e @ e
    return e[:6, :6], e[:6, 6:]


def test_default_spline_pd_gains_are_stable_at_100_hz(circles):
    """SplinePDConfig's docstring: poles of modulus <= 0.84, damping ratio >= 0.63 at the lab's
    configurations (B1's via points, B2c's ends, C4's path), the nominal M(q) and plant friction."""
    config, nominal = SplinePDConfig(), NominalModel()
    gains = np.hstack([np.diag(config.kp), np.diag(config.kv)])
    configurations = [np.array(q) for q in B1_POINTS] + [np.array(APPROACH_CONFIGURATION)]
    configurations += [kinematics.inverse(circles.sample(t)[0]) for t in np.arange(0.0, 20.0, 0.5)]
    moduli, damping = [], []
    for q in configurations:
        phi, gamma = zoh_transition(nominal.mass_matrix(q), nominal.viscous, 0.01)
        poles = np.linalg.eigvals(phi - gamma @ gains).astype(complex)
        s = np.log(poles) / 0.01  # the continuous poles they hold for 10 ms
        moduli.append(np.abs(poles).max())
        damping.append((-s.real / np.abs(s)).min())
    assert max(moduli) <= 0.84 and min(damping) >= 0.63, (max(moduli), min(damping))
    assert max(moduli) > 0.83 and min(damping) < 0.64  # the bounds are the worst case's, not loose


def test_knots_are_at_most_knot_spacing_apart_when_it_does_not_divide_the_duration():
    from stubs import Fixed

    for duration, segments in ((1.05, 11), (1.0, 10)):
        spline = task_to_joint_spline(Fixed((0.6, 0.35, 0.0), duration=duration), knot_spacing=0.1)
        assert len(spline.segments) == segments
        assert max(s.tf - s.t0 for s in spline.segments) <= 0.1 + 1e-12


class _TurningWrist:
    """Joint 3 alone turning through pi (where the inverse kinematics' q3 jumps a turn), the tip on
    a circle about the wrist."""

    duration, space = 1.0, "task"

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        q = np.stack(np.broadcast_arrays(0.3, 0.9, math.pi - 0.1 + 0.2 * t), axis=-1)
        velocity = (kinematics.jacobian(q) @ np.array([0.0, 0.0, 0.2])[:, None])[..., 0]
        return kinematics.forward(q), velocity, np.zeros_like(velocity)


def test_a_path_through_a_joint_angle_of_pi_becomes_a_continuous_joint_spline():
    path, times = _TurningWrist(), np.linspace(0.0, 1.0, 101)
    q = task_to_joint_spline(path, knot_spacing=0.1).sample(times)[0]
    assert np.abs(np.diff(q, axis=0)).max() < 0.01  # no joint swings a turn between two knots
    np.testing.assert_allclose(q[-1] - q[0], [0.0, 0.0, 0.2], atol=1e-9)


def test_a_task_path_is_splined_through_the_nominal_models_joint_offsets():
    from stubs import Fixed

    from puma_env.robot_model import load_robot_model

    nominal = NominalModel(load_robot_model("pumasim"))
    assert np.abs(nominal.joint_offsets).max() > 0.01
    pose = kinematics.forward(APPROACH_CONFIGURATION + nominal.joint_offsets, nominal.link_lengths)
    ctrl = JointSplineController(nominal=nominal)
    ctrl.reset(Fixed(tuple(pose.tolist())))
    q_d = ctrl.joint_trajectory.sample(0.5)[0]
    np.testing.assert_allclose(kinematics.forward(q_d + nominal.joint_offsets, nominal.link_lengths), pose, atol=1e-9)


def test_for_move_builds_the_minimum_duration_spline_within_the_limits_given():
    dq_max, ddq_max = np.array([1.0, 0.8, 1.5]), np.array([4.0, 3.0, 6.0])
    ctrl = JointSplineController.for_move(np.zeros(3), APPROACH_CONFIGURATION, dq_max=dq_max, ddq_max=ddq_max)
    expected = min_duration_spline(np.zeros(3), APPROACH_CONFIGURATION, dq_max, ddq_max)
    times = np.linspace(0.0, expected.duration, 7)
    assert ctrl.trajectory.duration == expected.duration
    for got, want in zip(ctrl.trajectory.sample(times), expected.sample(times), strict=True):
        np.testing.assert_array_equal(got, want)


def test_with_ranges_the_spline_starts_at_the_turn_of_its_first_knot_nearest_each_ranges_middle():
    from puma_env.model import joint_ranges

    path = preset("circle")
    ranges = joint_ranges()
    ranges[0] += 2.0 * np.pi  # joint 1's range a turn up: the IK's angle lies in it a turn up
    times = np.linspace(0.0, path.duration, 51)
    plain = task_to_joint_spline(path, 0.1).sample(times)[0]
    turned = task_to_joint_spline(path, 0.1, ranges=ranges).sample(times)[0]
    np.testing.assert_allclose(turned - plain, np.tile([2.0 * np.pi, 0.0, 0.0], (51, 1)), atol=1e-12)
    np.testing.assert_array_equal(task_to_joint_spline(path, 0.1, ranges=joint_ranges()).sample(times)[0], plain)
