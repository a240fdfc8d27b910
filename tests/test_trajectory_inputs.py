"""The trajectories' refusals of bad arguments: a ValueError naming the value and what was expected,
never a TypeError or numpy's own message, and no endless draw of an impossible path."""

from __future__ import annotations

import numpy as np
import pytest
from messages import exactly

from puma_env.trajectories import (
    TabulatedTrajectory,
    check_feasible,
    load_trajectory,
    min_duration_spline,
    preset,
    via_point_spline,
)
from puma_env.trajectories.sampler import PathDistribution, sample_path


def test_a_region_too_small_for_min_segment_is_refused_not_drawn_forever():
    with pytest.raises(ValueError, match=exactly(
        "min_segment must be below the diagonal of region_x x region_y (0.000 m) for polylines to be drawn, got 0.05"
    )):  # fmt: skip
        PathDistribution(region_x=(0.5, 0.5), region_y=(0.3, 0.3))
    PathDistribution(region_x=(0.5, 0.5), region_y=(0.3, 0.3), weights=(1, 1, 0, 0))  # no polylines: fine


def test_a_polyline_that_can_hardly_be_drawn_ends_in_a_value_error():
    """A region whose diagonal just exceeds min_segment: points must land in opposite corners."""
    dist = PathDistribution(region_x=(0.5, 0.5354), region_y=(0.3, 0.3354), weights=(0, 0, 1, 0), max_tries=1)
    with pytest.raises(ValueError, match="no feasible path in 1 draws") as error:
        sample_path(np.random.default_rng(0), dist=dist)
    assert "the last: no draw fit the region (a polyline's points min_segment apart" in str(error.value)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("weights", 5, "weights must be 4 numbers >= 0, not all 0 (for ('circle', 'blended_circle', 'polyline', "
         "'word')), got 5"),
        ("weights", "abcd", "weights must be 4 numbers >= 0, not all 0 (for ('circle', 'blended_circle', 'polyline', "
         "'word')), got 'abcd'"),
        ("points", 5, "points must be a pair of integers 2 <= low <= high, got 5"),
    ],
)  # fmt: skip
def test_path_distribution_fields_of_the_wrong_type(field, value, message):
    with pytest.raises(ValueError, match=exactly(message)):
        PathDistribution(**{field: value})


def test_path_distribution_from_what_is_no_mapping():
    with pytest.raises(ValueError, match=exactly("a path distribution is a mapping of its fields, got 5")):
        PathDistribution.from_mapping(5)  # type: ignore[arg-type]


def test_a_table_needs_three_sample_arrays_of_a_trajectory():
    circle = preset("circle")
    with pytest.raises(
        ValueError, match=exactly("samples must be three (1, 3) arrays (p, dp, ddp), got 2 of shapes [(1, 3), (1, 3)]")
    ):
        TabulatedTrajectory(circle, [0.0], (np.zeros((1, 3)), np.zeros((1, 3))))  # type: ignore[arg-type]
    with pytest.raises(
        ValueError, match=exactly("TabulatedTrajectory tabulates a trajectory (with sample(t)), got 'circle'")
    ):
        TabulatedTrajectory("circle", [0.0])  # type: ignore[arg-type]


@pytest.mark.parametrize("t", [1j, "1", np.array([1j, 0.0])])
def test_sample_refuses_complex_and_string_times(t):
    with pytest.raises(ValueError, match=exactly(f"time t must be real numbers, got {t!r}")):
        preset("circle").sample(t)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (
            lambda: check_feasible("circle"),
            "check_feasible needs a trajectory with duration, space and sample(t); str has no 'duration'",
        ),
        (lambda: check_feasible(preset("circle"), "seed"), "model must be a mujoco.MjModel or None, got 'seed'"),
        (lambda: load_trajectory(5), "a trajectory file is a YAML file path, got 5"),
    ],
)
def test_check_feasible_and_load_trajectory_refuse_the_wrong_types_by_name(call, message):
    with pytest.raises(ValueError, match=exactly(message)):
        call()


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: via_point_spline("abc", [0.0, 1.0]), "points must be real numbers, got 'abc'"),
        (lambda: via_point_spline(np.zeros((2, 3)), ["0", "1"]), "times must be real numbers, got ['0', '1']"),
        (lambda: min_duration_spline("abc", np.zeros(3)), "q0 must be real numbers, got 'abc'"),
        (lambda: min_duration_spline(np.zeros(3), np.ones(3), "fast"), "dq_max must be real numbers, got 'fast'"),
    ],
)
def test_joint_splines_refuse_strings_by_name(call, message):
    with pytest.raises(ValueError, match=exactly(message)):
        call()


CIRCLE_CENTER = "trajectory type 'circle': center must be 2 finite numbers, got "
BLEND_DIRECTION = "trajectory type 'blended_circle': direction must be 1 (ccw) or -1 (clockwise), got "


@pytest.mark.parametrize(
    ("config", "message"),
    [
        ({"type": "circle", "center": [0.6, "a"]}, CIRCLE_CENTER + "[0.6, 'a']"),
        ({"type": "circle", "center": [0.6, [1, 2]]}, CIRCLE_CENTER + "[0.6, [1, 2]]"),
        ({"type": "circle", "center": [[0.6], [0.35]]}, CIRCLE_CENTER + "[[0.6], [0.35]]"),
        ({"type": "blended_circle", "direction": True}, BLEND_DIRECTION + "True"),
        ({"type": "blended_circle", "direction": -1.0}, BLEND_DIRECTION + "-1.0"),
    ],
)
def test_a_point_or_direction_of_the_wrong_kind_is_named(config, message):
    from puma_env.trajectories import trajectory_from_config

    with pytest.raises(ValueError, match=exactly(message)):
        trajectory_from_config(config)
