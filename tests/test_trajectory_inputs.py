"""The trajectories' refusals of bad arguments: a ValueError naming the value and what was expected,
never a TypeError or numpy's own message, and no endless draw of an impossible path."""

from __future__ import annotations

import numpy as np
import pytest
from messages import exactly

from puma_env.trajectories import (
    Circle,
    TabulatedTrajectory,
    check_feasible,
    load_trajectory,
    min_duration_spline,
    preset,
    trajectory_from_config,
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


# The env's rule for a trajectory's duration, with 0 allowed (a hold of duration 0 is one sample).
DURATION_RULE = (
    "trajectory.duration must be a finite number in [0, 3600] [s], the longest episode the env tabulates "
    "(an hour of 1 ms control steps: 3.6 million desired states, 0.26 GB), got "
)


class _Lasting:
    """The C1 circle's samples, over any duration."""

    space = "task"
    sample = staticmethod(preset("circle").sample)

    def __init__(self, duration):
        self.duration = duration


@pytest.mark.parametrize(
    ("duration", "got"),
    [(1e12, "1000000000000.0"), (3600.5, "3600.5"), (-1.0, "-1.0"), (float("nan"), "nan"), (float("inf"), "inf"),
     ("5", "'5'")],
)  # fmt: skip
def test_check_feasible_refuses_a_duration_the_env_refuses_before_sampling_it(duration, got):
    # Before: a MemoryError asking for 728 TiB of sample times (1e12 s), an IndexError (-1), math's
    # errors (nan, inf), and 3600.5 s and '5' (as 5 s) sampled and passed.
    with pytest.raises(ValueError, match=exactly(DURATION_RULE + got)):
        check_feasible(_Lasting(duration))


def test_a_config_lasting_past_the_envs_longest_is_refused_before_it_is_sampled(tmp_path):
    # Before: check_feasible's sample times of a billion turns, a MemoryError of 3.64 TiB (1e5 turns
    # took 24 GB); unchecked (check=False), the circle was built.
    message = "trajectory type 'circle': " + DURATION_RULE + repr(Circle(turns=1.0e9).duration)
    for check in (True, False):
        with pytest.raises(ValueError, match=exactly(message)):
            trajectory_from_config({"type": "circle", "turns": 1.0e9}, check=check)
    (tmp_path / "long.yaml").write_text("type: circle\nturns: 1.0e+9\n")
    with pytest.raises(ValueError, match=exactly(f"{tmp_path / 'long.yaml'}: {message}")):
        load_trajectory(tmp_path / "long.yaml")
    assert trajectory_from_config({"type": "min_duration", "q0": [0, 0, 0], "qf": [0, 0, 0]}).duration == 0.0


def test_a_duration_range_past_the_envs_longest_is_refused_when_the_distribution_is_made():
    # Before: accepted; the env's every reset then checked paths of a day, for minutes.
    message = "duration must be a pair of finite numbers with 0 < low <= high <= 3600, got (100000.0, 100001.0)"
    with pytest.raises(ValueError, match=exactly(message)):
        PathDistribution(duration=(1e5, 1e5 + 1))
    assert PathDistribution(duration=(5.0, 3600.0)).duration == (5.0, 3600.0)


def test_a_path_drawn_at_the_longest_duration_is_taken_with_its_rounding():
    """A blended circle drawn at duration (3600, 3600) comes out 3600.0000000000005 s; refusing it
    made the env's reset fail on a distribution it had accepted."""
    from types import SimpleNamespace

    from puma_env.trajectories.base import check_duration

    assert check_duration(SimpleNamespace(duration=3600.0000000000005)) == 3600.0000000000005
    with pytest.raises(ValueError, match=r"got 3600\.001$"):
        check_duration(SimpleNamespace(duration=3600.001))


def test_a_dt_too_fine_for_the_duration_is_refused_before_sampling():
    # Before: a MemoryError asking for 36.4 TiB of sample times (5 s every 1e-12 s).
    message = (
        "dt must be a finite number >= 1.38889e-06 [s] for a duration of 5 s, at most 3.6 million samples (an hour "
        "every 1 ms), got 1e-12"
    )
    with pytest.raises(ValueError, match=exactly(message)):
        check_feasible(preset("circle"), dt=1e-12)
