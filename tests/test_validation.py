"""One rule per kind of refused argument (``puma_env.validation``): the same mistake reads the same
in the env, the model, the trajectories, the feasibility check and the controllers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from messages import exactly

from controllers import SplinePDConfig, task_to_joint_spline
from puma_env import PumaTrackEnv, kinematics, load_model
from puma_env.model import set_payload
from puma_env.trajectories import Circle, check_feasible, preset
from puma_env.validation import check_choice, check_number, check_whole, number_rule


@pytest.mark.parametrize(
    ("kwargs", "rule"),
    [({}, "a finite number"), ({"minimum": 0.0}, "a finite number >= 0"),
     ({"minimum": 0.0, "strict": True, "unit": "m"}, "a finite number > 0 [m]"),
     ({"minimum": 0.25, "unit": "s"}, "a finite number >= 0.25 [s]")],
)  # fmt: skip
def test_number_rule(kwargs, rule):
    assert number_rule(**kwargs) == rule


@pytest.mark.parametrize(
    ("value", "shown"),
    [(float("nan"), "nan"), (math.inf, "inf"), (-1, "-1"), (-0.5, "-0.5"), (np.float64(-2.0), "-2.0"),
     ("1.0", "'1.0'"), (True, "True"), (None, "None"), ([1.0], "[1.0]")],
)  # fmt: skip
def test_check_number_refuses_with_the_value_as_given(value, shown):
    with pytest.raises(ValueError, match=exactly(f"x must be a finite number >= 0 [kg], got {shown}")):
        check_number("x", value, 0.0, unit="kg")


def test_check_number_accepts_and_returns_floats():
    assert check_number("x", 0, 0.0) == 0.0 and type(check_number("x", np.int64(3), 0.0)) is float
    assert check_number("x", -5.0) == -5.0
    with pytest.raises(ValueError, match=exactly("x must be a finite number > 0, got 0")):
        check_number("x", 0, 0.0, strict=True)


def test_check_whole_and_check_choice():
    assert check_whole("n", np.int64(2)) == 2 and check_whole("seed", 0, 0) == 0
    for bad in (0, 2.0, True, "3"):
        with pytest.raises(ValueError, match=exactly(f"n must be a whole number >= 1, got {bad!r}")):
            check_whole("n", bad)
    assert check_choice("elbow", "up", ("down", "up")) == "up"
    with pytest.raises(ValueError, match=exactly("elbow must be one of ['down', 'up'], got None")):
        check_choice("elbow", None, ("down", "up"))


# The same mistake in different modules: one message.
SAME_MISTAKE = [
    ("friction_scale must be a finite number >= 0, got nan",
     [lambda: PumaTrackEnv(friction_scale=float("nan")), lambda: load_model(friction_scale=float("nan"))]),
    ("payload must be a finite number >= 0, got -1.0",
     [lambda: PumaTrackEnv(payload=-1.0), lambda: load_model(payload=-1.0),
      lambda: set_payload(load_model(), -1.0)]),
    ("elbow must be one of ['down', 'up'], got 'left'",
     [lambda: kinematics.inverse(np.array([0.6, 0.35, 0.0]), elbow="left"),
      lambda: check_feasible(preset("line"), elbow="left"), lambda: SplinePDConfig(elbow="left")]),
    ("knot_spacing must be a finite number > 0 [s], got 0.0",
     [lambda: SplinePDConfig(knot_spacing=0.0), lambda: task_to_joint_spline(preset("circle"), knot_spacing=0.0)]),
    ("radius must be a finite number > 0 [m], got 0.0", [lambda: Circle(radius=0.0)]),
]  # fmt: skip


@pytest.mark.parametrize(("message", "calls"), SAME_MISTAKE, ids=[m.split(" ")[0] for m, _ in SAME_MISTAKE])
def test_the_same_mistake_reads_the_same_everywhere(message, calls):
    for call in calls:
        with pytest.raises(ValueError, match=exactly(message)):
            call()
