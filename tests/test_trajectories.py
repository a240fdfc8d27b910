"""Trajectories: the seed's B1 table, B2 limits, C1 and C4 values, the C5 polylines."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from messages import exactly

from puma_env import trajectories as tr

PI = math.pi


# --- B1 -----------------------------------------------------------------------------------------

# The seed's table names the coefficients <joint letter><segment><power>: "a" is joint 1 and "b"
# joint 2 (joint 3 does not move, all its coefficients are 0); the first index is the segment
# (1: 0 -> 2.5 s in t, 2: 2.5 -> 5 s in t - t_via), the second the power of time. Checked by the
# seed's formulas: a20 = q1(t_via) = -pi/4 and a21 = the via velocity of joint 1 = -pi/10, while
# b20 = q2(t_via) = pi/2 and b21 = 0 (joint 2 reverses at the via point).
B1_TABLE = {
    # (joint, segment): (x0, x1, x2, x3)
    (0, 0): (0.0, 0.0, -10 * PI / 125, 2 * PI / 125),  # a10 .. a13
    (0, 1): (-PI / 4, -PI / 10, -5 * PI / 125, 2 * PI / 125),  # a20 .. a23
    (1, 0): (0.0, 0.0, 30 * PI / 125, -8 * PI / 125),  # b10 .. b13
    (1, 1): (PI / 2, 0.0, -15 * PI / 125, 4 * PI / 125),  # b20 .. b23
    (2, 0): (0.0, 0.0, 0.0, 0.0),
    (2, 1): (0.0, 0.0, 0.0, 0.0),
}


def test_b1_reproduces_every_coefficient_of_the_seed_table():
    spline = tr.via_point_spline(
        [(0, 0, 0), (-PI / 4, PI / 2, 0), (-PI / 2, PI / 4, 0)],
        [0.0, 2.5, 5.0],
    )
    assert len(spline.segments) == 2 and spline.duration == 5.0
    assert [(s.t0, s.tf) for s in spline.segments] == [(0.0, 2.5), (2.5, 5.0)]
    for (joint, segment), expected in B1_TABLE.items():
        seg = spline.segments[segment]
        got = (seg.a0[joint], seg.a1[joint], seg.a2[joint], seg.a3[joint])
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12, err_msg=f"joint {joint}, segment {segment}")
        np.testing.assert_allclose(seg.coefficients[:, joint], expected, rtol=0, atol=1e-12)


def test_b1_passes_the_points_with_the_heuristic_velocities():
    spline = tr.lab_via_point_spline()
    for t, point, velocity in zip(tr.B1_TIMES, tr.B1_POINTS, [(0, 0, 0), (-PI / 10, 0, 0), (0, 0, 0)], strict=True):
        q, dq, _ = spline.sample(t)
        np.testing.assert_allclose(q, point, atol=1e-12)
        np.testing.assert_allclose(dq, velocity, atol=1e-12)


def test_via_point_heuristic_zero_on_reversal_and_flat_segments():
    points = np.array([(0, 0, 0), (1, 1, 0), (2, 0, 0), (3, 0, 1)], float)
    times = np.array([0, 1, 2, 4], float)
    v = tr.via_point_velocities(points, times)
    np.testing.assert_array_equal(v[[0, -1]], 0.0)
    # joint 1 keeps going (the means of slopes 1, 1 and 1, 0.5); joint 2 reverses, then is flat;
    # joint 3 is flat, then moves
    np.testing.assert_allclose(v[1], (1.0, 0.0, 0.0))
    np.testing.assert_allclose(v[2], (0.75, 0.0, 0.0))


@pytest.mark.parametrize(
    "points, times, match",
    [
        ([(0, 0, 0)], [0.0], "points must be a finite (n, 3) array with n >= 2 [rad], got shape (1, 3)"),
        ([(0, 0, 0), (1, 1, 1)], [0.0, 0.0], "times must start at 0 and increase strictly [s], got [0.0, 0.0]"),
        ([(0, 0, 0), (1, 1, 1)], [1.0, 2.0], "times must start at 0 and increase strictly [s], got [1.0, 2.0]"),
        ([(0, 0), (1, 1)], [0.0, 1.0], "points must be a finite (n, 3) array with n >= 2 [rad], got shape (2, 2)"),
        (
            [(0, 0, 0), (1, 1, 1)],
            [0.0, 1.0, 2.0],
            "times must be 2 finite numbers (one per point) [s], got [0.0, 1.0, 2.0]",
        ),
    ],
)
def test_via_point_spline_rejects_bad_input(points, times, match):
    with pytest.raises(ValueError, match=exactly(match)):
        tr.via_point_spline(points, times)


# --- B2 -----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "q0, qf, dq_max, ddq_max, active",
    [
        ((0, 0, 0), tr.APPROACH_CONFIGURATION, None, None, ("ddq", 1)),  # B2c: joint 2's acceleration
        ((0, 0, 0), (2.0, -0.5, 0.3), None, None, ("dq", 0)),  # a long shoulder move: its speed
        ((0.5, 1.0, -1.0), (-0.5, 1.2, 1.0), (2.0, 2.0, 0.5), (4.0, 4.0, 8.0), ("dq", 2)),
    ],
)
def test_b2_limits_met_with_one_active(q0, qf, dq_max, ddq_max, active):
    spline = tr.min_duration_spline(q0, qf, dq_max, ddq_max)
    vmax = np.asarray(tr.DEFAULT_DQ_MAX if dq_max is None else dq_max)
    amax = np.asarray(tr.DEFAULT_DDQ_MAX if ddq_max is None else ddq_max)
    T = spline.duration
    t = np.linspace(0.0, T, 4001)
    q, dq, ddq = spline.sample(t)
    np.testing.assert_allclose(q[0], q0, atol=1e-12)
    np.testing.assert_allclose(q[-1], qf, atol=1e-12)
    np.testing.assert_allclose(dq[[0, -1]], 0.0, atol=1e-12)  # all joints start and arrive at rest
    assert np.all(np.abs(dq) <= vmax + 1e-9) and np.all(np.abs(ddq) <= amax + 1e-9)
    # The extremes of a rest-to-rest cubic: the speed mid-way, the acceleration at the ends.
    peak_speed = np.abs(spline.sample(T / 2)[1])
    peak_accel = np.abs(spline.sample(0.0)[2])
    kind, joint = active
    if kind == "dq":
        assert peak_speed[joint] == pytest.approx(vmax[joint], abs=1e-9)
    else:
        assert peak_accel[joint] == pytest.approx(amax[joint], abs=1e-9)
    # exactly one limit is tight: the one that sets the duration
    tight = np.isclose(peak_speed, vmax, atol=1e-9) | np.isclose(peak_accel, amax, atol=1e-9)
    assert tight.sum() == 1


def test_b2c_duration_is_the_acceleration_bound_of_joint_2():
    move = tr.approach_move()
    assert move.duration == pytest.approx(math.sqrt(6 * 0.967 / tr.DEFAULT_DDQ_MAX[1]), abs=1e-12)
    np.testing.assert_allclose(move.sample(move.duration)[0], tr.APPROACH_CONFIGURATION, atol=1e-12)


def test_b2_zero_move_is_a_hold_of_duration_zero():
    q = (0.1, 0.2, -0.3)
    spline = tr.min_duration_spline(q, q)
    assert spline.duration == 0.0
    for t in (-1.0, 0.0, 3.0):
        p, dp, ddp = spline.sample(t)
        np.testing.assert_array_equal(p, q)
        np.testing.assert_array_equal(dp, 0.0)
        np.testing.assert_array_equal(ddp, 0.0)
    p, dp, _ = spline.sample(np.array([0.0, 1.0]))
    np.testing.assert_array_equal(p, [q, q])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"dq_max": (1.0, 0.0, 1.0)}, "dq_max must be 3 finite numbers > 0 [rad/s], got (1.0, 0.0, 1.0)"),
        ({"ddq_max": (1.0, 1.0)}, "ddq_max must be 3 finite numbers > 0 [rad/s^2], got (1.0, 1.0)"),
        ({"dq_max": (1.0, float("nan"), 1.0)}, "dq_max must be 3 finite numbers > 0 [rad/s], got (1.0, nan, 1.0)"),
    ],
)
def test_b2_rejects_bad_limits(kwargs, match):
    with pytest.raises(ValueError, match=exactly(match)):
        tr.min_duration_spline((0, 0, 0), (1, 1, 1), **kwargs)


def test_joint_spline_rejects_gaps():
    a = tr.CubicSegment.from_boundary((0, 0, 0), (1, 1, 1), (0, 0, 0), (0, 0, 0), 0.0, 1.0)
    b = tr.CubicSegment.from_boundary((1, 1, 1), (0, 0, 0), (0, 0, 0), (0, 0, 0), 1.5, 2.0)
    with pytest.raises(ValueError, match=exactly("segment 1 starts at 1.5 but segment 0 ends at 1.0")):
        tr.JointSpline((a, b))


# --- C1 -----------------------------------------------------------------------------------------


def test_c1_circle_samples():
    circle = tr.preset("circle")
    omega, r, c = 2 * PI / 5, 0.2, np.array([0.6, 0.35])
    assert circle.space == "task" and circle.duration == pytest.approx(5.0, abs=1e-12)
    p0, dp0, _ = circle.sample(0.0)
    np.testing.assert_allclose(p0, (0.8, 0.35, 0.0), atol=1e-15)
    np.testing.assert_allclose(dp0, (0.0, r * omega, 0.0), atol=1e-15)  # the intended jump at t = 0
    np.testing.assert_allclose(circle.sample(5.0)[0], p0, atol=1e-12)  # one period
    t = np.linspace(0.0, 5.0, 501)
    p, dp, ddp = circle.sample(t)
    np.testing.assert_allclose(np.linalg.norm(p[:, :2] - c, axis=1), r, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(dp[:, :2], axis=1), r * omega, atol=1e-12)
    np.testing.assert_allclose(ddp[:, :2], -(omega**2) * (p[:, :2] - c), atol=1e-12)
    np.testing.assert_array_equal(p[:, 2], 0.0)
    np.testing.assert_array_equal(dp[:, 2], 0.0)
    # a quarter turn later (1.25 s), counter-clockwise: at the top
    np.testing.assert_allclose(circle.sample(1.25)[0], (0.6, 0.55, 0.0), atol=1e-12)


def test_circle_direction_and_clamping():
    cw = tr.Circle(angular_velocity=-PI, turns=0.5, start_angle=PI / 2)
    assert cw.duration == pytest.approx(1.0)
    np.testing.assert_allclose(cw.sample(0.5)[0], (0.8, 0.35, 0.0), atol=1e-12)  # clockwise from the top
    p, dp, ddp = cw.sample(2.0)
    np.testing.assert_allclose(p, (0.6, 0.15, 0.0), atol=1e-12)
    np.testing.assert_array_equal(dp, 0.0)
    np.testing.assert_array_equal(ddp, 0.0)
    p, dp, _ = cw.sample(-1.0)
    np.testing.assert_allclose(p, (0.6, 0.55, 0.0), atol=1e-12)
    np.testing.assert_array_equal(dp, 0.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"radius": -0.1}, "radius must be a finite number > 0 [m], got -0.1"),
        ({"angular_velocity": 0.0}, "angular_velocity must be nonzero [rad/s] (its sign is the direction), got 0"),
        ({"center": (0.6,)}, "center must be 2 finite numbers, got (0.6,)"),
        ({"turns": 0}, "turns must be a finite number > 0 [turns], got 0"),
        ({"orientation": float("inf")}, "orientation must be a finite number [rad], got inf"),
    ],
)
def test_circle_rejects_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=exactly(match)):
        tr.Circle(**kwargs)


# --- C4 -----------------------------------------------------------------------------------------


def test_c4_profile_values_and_bounds():
    profile = tr.BlendProfile()
    assert profile.duration == pytest.approx(20.0, abs=1e-12) and profile.blend_time == pytest.approx(5.0)
    assert profile.beta(5.0) == pytest.approx(PI, abs=1e-12)
    assert profile.beta(15.0) == pytest.approx(5 * PI, abs=1e-12)
    assert profile.beta(20.0) == pytest.approx(6 * PI, abs=1e-12)
    assert profile.beta(0.0) == 0.0 and profile.beta_dot(0.0) == 0.0 and profile.beta_dot(20.0) == 0.0
    assert profile.beta_dot(10.0) == pytest.approx(2 * PI / 5, abs=1e-12)
    t = np.linspace(-1.0, 21.0, 22001)
    beta, rate, accel = profile.beta(t), profile.beta_dot(t), profile.beta_ddot(t)
    assert np.all(rate <= 2 * PI / 5 + 1e-12) and np.all(rate >= 0.0)
    assert np.all(np.abs(accel) <= 2 * PI / 25 + 1e-12)
    assert np.all(np.diff(beta) >= 0.0)
    assert np.max(np.abs(np.diff(rate))) <= 2 * PI / 25 * 1e-3 + 1e-12  # the rate is continuous
    np.testing.assert_allclose(np.gradient(beta, t)[1:-1], rate[1:-1], atol=1e-3)  # 6.3e-5 here (1 ms steps)


def test_c4_profile_triangular_when_the_turns_are_too_few():
    profile = tr.BlendProfile(turns=0.5)  # pi < (2 pi/5)^2 / (2 pi/25) = 2 pi: max_rate never reached
    assert profile.triangular
    assert profile.duration == pytest.approx(2 * math.sqrt(PI / (2 * PI / 25)))
    half = profile.duration / 2
    assert profile.beta(half) == pytest.approx(PI / 2) and profile.beta(profile.duration) == pytest.approx(PI)
    assert profile.beta_dot(half) == pytest.approx(profile.peak_rate) and profile.peak_rate < 2 * PI / 5
    assert not tr.BlendProfile().triangular


def test_c4_blended_circle_follows_the_profile():
    circle = tr.preset("blended_circles")
    profile = tr.BlendProfile()
    assert circle.duration == pytest.approx(20.0)
    t = np.linspace(0.0, 20.0, 2001)
    p, dp, ddp = circle.sample(t)
    beta = profile.beta(t)
    np.testing.assert_allclose(p[:, 0], 0.6 + 0.2 * np.cos(beta), atol=1e-12)
    np.testing.assert_allclose(p[:, 1], 0.35 + 0.2 * np.sin(beta), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(dp[:, :2], axis=1), 0.2 * profile.beta_dot(t), atol=1e-12)
    np.testing.assert_allclose(dp[[0, -1]], 0.0, atol=1e-15)  # no velocity jump, unlike C1
    # tangential part of the acceleration is r beta-ddot
    tangent = dp[:, :2] / np.maximum(np.linalg.norm(dp[:, :2], axis=1, keepdims=True), 1e-300)
    moving = profile.beta_dot(t) > 0
    np.testing.assert_allclose(
        np.sum(ddp[moving, :2] * tangent[moving], axis=1), 0.2 * profile.beta_ddot(t)[moving], atol=1e-12
    )


def test_blended_circle_clockwise():
    cw = tr.blended_circle(direction=-1, turns=1.0)
    p, dp, _ = cw.sample(1.0)
    assert p[1] < 0.35 and dp[1] < 0.0
    with pytest.raises(ValueError, match=exactly("direction must be 1 (ccw) or -1 (clockwise), got 2")):
        tr.blended_circle(direction=2)


# --- C5 -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["line", "square", "word"])
def test_polyline_presets_stop_at_corners_within_limits(name):
    path = tr.preset(name)
    starts = np.cumsum(
        [0.0]
        + [
            tr.segment_duration(np.linalg.norm(np.subtract(b, a)), 0.2, 0.5)
            for a, b in zip(path.points, path.points[1:], strict=False)
        ]
    )
    assert path.duration == pytest.approx(starts[-1])
    p, dp, _ = path.sample(starts)
    np.testing.assert_allclose(p[:, :2], path.points, atol=1e-12)
    np.testing.assert_allclose(dp, 0.0, atol=1e-12)
    t = np.linspace(0.0, path.duration, 40001)
    _, dp, ddp = path.sample(t)
    speed, accel = np.linalg.norm(dp[:, :2], axis=1), np.linalg.norm(ddp[:, :2], axis=1)
    assert speed.max() <= 0.2 + 1e-9 and accel.max() <= 0.5 + 1e-9
    assert max(speed.max() / 0.2, accel.max() / 0.5) > 0.99  # some segment uses a limit
    np.testing.assert_array_equal(p[:, 2], 0.0)
    for start, end in itertools.pairwise(starts):  # each segment as fast as its limits allow
        _, dp, ddp = path.sample(np.linspace(start, end, 4001))
        used = max(np.linalg.norm(dp[:, :2], axis=1).max() / 0.2, np.linalg.norm(ddp[:, :2], axis=1).max() / 0.5)
        assert used > 1.0 - 1e-4, (start, end, used)


def test_line_goes_back_and_forth():
    path = tr.preset("line")
    assert path.points == ((0.8, 0.35), (0.4, 0.35), (0.8, 0.35))
    assert tr.line(repeats=2).points == ((0.8, 0.35), (0.4, 0.35)) * 2 + ((0.8, 0.35),)


def test_square_is_a_closed_square():
    corners = np.array(tr.preset("square").points)
    assert len(corners) == 5 and np.allclose(corners[0], corners[-1])
    sides = np.linalg.norm(np.diff(corners, axis=0), axis=1)
    np.testing.assert_allclose(sides, 0.2 * math.sqrt(2), atol=1e-12)
    np.testing.assert_allclose(corners[0], (0.6 + 0.2 / math.sqrt(2), 0.35 - 0.2 / math.sqrt(2)), atol=1e-12)


@pytest.mark.parametrize(
    "points, match",
    [([(0.5, 0.3)], "a polyline needs at least 2 points, got 1"),
     ([(0.5, 0.3), (0.5, 0.3)], "points[0] and points[1] coincide at (0.5, 0.3): drop the repeat"),
     ([(0.5, 0.3, 0.0)], "points[0] must be 2 finite numbers, got (0.5, 0.3, 0.0)")],
)  # fmt: skip
def test_polyline_rejects_bad_points(points, match):
    with pytest.raises(ValueError, match=exactly(match)):
        tr.PolylinePath(points)
