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
