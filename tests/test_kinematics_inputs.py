"""puma_env.kinematics' refusals of bad arguments: a ValueError naming the argument and what was
expected, never numpy's own words or a NaN."""

from __future__ import annotations

import re

import numpy as np
import pytest

from puma_env import kinematics as kin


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
