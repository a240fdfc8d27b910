"""puma_env.kinematics' refusals of bad arguments: a ValueError naming the argument and what was
expected, never numpy's own words or a NaN."""

from __future__ import annotations

import re

import numpy as np
import pytest

from puma_env import kinematics as kin
from puma_env.model import default_link_lengths


@pytest.mark.parametrize("lengths", [(0.0, 0.5, 0.1), (0.5, 0.0, 0.1)])
def test_inverse_needs_both_arm_links(lengths):
    """forward takes a zero link (a point); inverse divides by L1 L2, so it refuses one, not NaN."""
    with pytest.raises(
        ValueError, match=re.escape(f"inverse kinematics needs L1 > 0 and L2 > 0 [m], got lengths {lengths!r}")
    ):
        kin.inverse([0.5, 0.0, 0.0], lengths=lengths)


def test_q_and_dq_of_different_shapes_are_refused_by_name():
    message = re.escape("q and dq must have shapes that broadcast, got (4, 3) and (2, 3)")  # not numpy's words
    for function in (kin.forward_and_velocity, kin.jacobian_dot, kin.forward_jacobian_and_jdot_dq):
        with pytest.raises(ValueError, match=message):
            function(np.zeros((4, 3)), np.zeros((2, 3)))


def test_strings_are_refused_by_name():
    with pytest.raises(ValueError, match=re.escape("q must be real numbers, got 'abc'")):
        kin.forward("abc")
    with pytest.raises(ValueError, match=re.escape("lengths must be real numbers, got ['a', 'b', 'c']")):
        kin.forward(np.zeros(3), ["a", "b", "c"])


def test_a_batch_of_q_with_one_dq_gives_a_velocity_for_every_q():
    q = np.array([[0.1, 0.9, -1.0], [0.3, 0.5, 0.2], [-0.4, 1.1, 0.0], [0.0, 0.0, 0.0]])
    dq = np.array([1.0, -0.5, 0.25])
    pose, velocity = kin.forward_and_velocity(q, dq)
    _, _, jdot_dq = kin.forward_jacobian_and_jdot_dq(q, dq)
    assert pose.shape == velocity.shape == jdot_dq.shape == (4, 3)
    np.testing.assert_allclose(velocity, kin.jacobian(q) @ dq, rtol=0, atol=1e-15)
    np.testing.assert_allclose(jdot_dq, kin.jacobian_dot(q, dq) @ dq, rtol=0, atol=1e-15)


def test_the_condition_number_is_inf_where_classify_says_singular():
    q = (np.pi / 2, -np.pi / 2, 0.0)  # the arm stretched out: sigma_min about 1e-17, not 0
    assert kin.classify(q) is kin.Singularity.SINGULAR
    assert kin.condition_number(q) == np.inf
    assert np.isfinite(kin.condition_number((0.096, 0.967, -1.061)))


def test_inverse_puts_q3_within_a_turn_for_a_tool_angle_a_turn_away():
    q = np.array([0.3, 0.9, -1.0])
    for turns in (-2, 1, 3):
        back = kin.inverse(kin.forward(q) + np.array([0.0, 0.0, 2 * np.pi * turns]))
        np.testing.assert_allclose(back, q, rtol=0, atol=1e-12)


def test_angles_within_a_turn_stay_to_the_bit_and_pi_wraps_to_minus_pi():
    inside = np.array([1e-12, -3.0, 3.0, -np.pi, np.nextafter(np.pi, 0.0)])
    assert np.array_equal(kin._within_a_turn(inside), inside)  # a wrap's additions would round 1e-12
    np.testing.assert_array_equal(kin._within_a_turn(np.array([np.pi, 3 * np.pi])), [-np.pi, -np.pi])


@pytest.mark.parametrize("angle", ["x", ["0.1", "0.2"], 1j])
def test_wrap_angle_refuses_what_is_no_real_number_by_name(angle):
    with pytest.raises(ValueError, match=re.escape(f"angle must be real numbers, got {angle!r}")):  # not numpy's words
        kin.wrap_angle(angle)


def test_wrap_angle_keeps_its_numbers():
    angles = np.array([-7.0, -np.pi, 0.0, 3.0, np.pi, 10.0])
    np.testing.assert_array_equal(kin.wrap_angle(angles), (angles + np.pi) % (2.0 * np.pi) - np.pi)
    assert kin.wrap_angle(3 * np.pi / 2) == pytest.approx(-np.pi / 2) and kin.wrap_angle(1) == 1.0


def test_the_wrist_centre_and_reach_margin_are_inverse_kinematics_own():
    l1, l2, _ = default_link_lengths()
    q = np.array([[0.1, 0.9, -1.0], [0.3, np.pi / 2 - 1e-3, 0.2], [-0.4, 0.0, 0.5]])  # the 2nd nearly stretched
    pose = kin.forward(q)
    wrist = kin.forward(q, (l1, l2, 0.0))[:, :2]  # the same arm without its tool
    distance = kin.wrist_distance(pose)
    np.testing.assert_allclose(distance, np.hypot(wrist[:, 0], wrist[:, 1]), rtol=0, atol=1e-15)
    margin = kin.reach_margin(distance)
    np.testing.assert_array_equal(margin, np.minimum(l1 + l2 - distance, distance - abs(l1 - l2)))
    assert margin[1] == pytest.approx(l1 + l2 - np.hypot(l1 + l2 * np.cos(1e-3), l2 * np.sin(1e-3)), abs=1e-12)
    beyond = pose[1] + [0.01, 0.0, 0.0]  # the stretched arm pushed 10 mm farther along x
    excess = -kin.reach_margin(kin.wrist_distance(beyond))
    with pytest.raises(ValueError, match=re.escape(f"is out of reach by {excess * 1e3:.3f} mm")):
        kin.inverse(beyond)
    assert kin.reach_margin(kin.wrist_distance(pose, (0.5, 0.5, 0.1)), (0.5, 0.5, 0.1)).shape == (3,)


def test_the_puma_tip_regressor_is_forward_puma_linear_in_the_geometry():
    from puma_env.puma560 import PUMA560, PumaGeometry

    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, (50, 3))
    for geometry in (PUMA560, PumaGeometry(0.5, 0.03, 0.4, 0.1)):
        tip = np.einsum("nij,j->ni", kin.puma_tip_regressor(q), geometry)
        np.testing.assert_allclose(tip, kin.forward_puma(q, geometry)[:, :2], rtol=0, atol=1e-15)
    assert kin.puma_tip_regressor(q[0]).shape == (2, 4)
