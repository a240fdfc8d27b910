"""check_feasible: reach, singularity, joint ranges and inverse-dynamics torques along a trajectory."""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np
import pytest
from messages import exactly

from puma_env import kinematics
from puma_env import trajectories as tr
from puma_env.model import joint_ranges, link_lengths, load_model, torque_limits
from puma_env.trajectories.feasibility import _when

L1, L2, L3 = link_lengths()


def test_rejects_a_circle_out_of_reach_with_when_and_the_worst_sample():
    report = tr.check_feasible(tr.Circle(center=(0.6, 0.35), radius=0.5))
    assert not report.ok
    # The wrist circle (tool upright): centre c = (0.6, 0.35 - L3), radius 0.5, angle omega t from +x;
    # its far point (direction beta) overshoots, and it is out of reach within gamma of beta.
    omega, c = 2 * math.pi / 5, math.hypot(0.6, 0.35 - L3)
    worst = c + 0.5 - (L1 + L2)
    # The worst sample lies at most dt / 2 = 5 ms from the far point: 0.5 (1 - cos(omega dt / 2)) = 1e-5 m
    # below it at most (3.6e-6 here), 5 ms away in time at most (4.1 ms here).
    assert -report.min_reach_margin.value == pytest.approx(worst, abs=1e-5)
    beta = math.atan2(0.35 - L3, 0.6)  # reached at t = beta / omega
    assert report.min_reach_margin.time == pytest.approx(beta / omega, abs=0.005)
    gamma = math.acos(((L1 + L2) ** 2 - c**2 - 0.5**2) / (2 * 0.5 * c))
    leaves, returns = math.floor((beta + gamma) / omega / 0.01), math.ceil((beta - gamma + 2 * math.pi) / omega / 0.01)
    assert report.problems[0].startswith(
        f"out of reach at t=0.00 to {leaves / 100:.2f} s and t={returns / 100:.2f} to 5.00 s "
        f"({leaves + 1 + 501 - returns} of 501 samples, every 0.01 s), the worst at t=0.24 s: the wrist centre "
        f"{c + 0.5:.4f} m from the shoulder, {worst * 1e3:.1f} mm farther than the arm's reach of "
    )
    assert np.all(np.isnan(report.torque[report.reach_margin < 0]))
    with pytest.raises(ValueError, match=r"^infeasible trajectory: out of reach at t=0\.00 to "):
        report.raise_if_infeasible()


def wrist_distances(path: tr.Trajectory, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(sample times, distance of the wrist centre from the shoulder) of a task path, from its samples."""
    times = tr.sample_times(path.duration, dt)
    x, y, alpha = path.sample(times)[0].T
    return times, np.hypot(x - L3 * np.sin(alpha), y - L3 * np.cos(alpha))


def test_the_out_of_reach_message_names_when_the_worst_sample_and_the_bound():
    # Out and back beyond the reach, stopping at the far point: out of reach from the start (the
    # first violation) to the end, the worst sample at the turn, t = the first segment's duration.
    path = tr.PolylinePath(((1.2, 0.35), (1.45, 0.35), (1.3, 0.35)))
    times, distance = wrist_distances(path, 0.01)
    k = int(np.argmax(distance))
    turn = tr.segment_duration(0.25, tr.DEFAULT_MAX_SPEED, tr.DEFAULT_MAX_ACCEL)
    assert times[k] == pytest.approx(turn, abs=0.004) and times[0] == 0.0
    expected = (
        f"infeasible trajectory: out of reach at t=0.00 to {path.duration:.2f} s ({times.size} of {times.size} "
        f"samples, every 0.01 s), the worst at t={times[k]:.2f} s: the wrist centre {distance[k]:.4f} m from the "
        f"shoulder, {(distance[k] - L1 - L2) * 1e3:.1f} mm farther than the arm's reach of {abs(L1 - L2):.4f} to "
        f"{L1 + L2:.4f} m"
    )
    assert expected == (  # as a reader sees it
        "infeasible trajectory: out of reach at t=0.00 to 3.75 s (376 of 376 samples, every 0.01 s), the worst at "
        "t=2.34 s: the wrist centre 1.4624 m from the shoulder, 617.8 mm farther than the arm's reach of 0.0216 to "
        "0.8446 m"
    )
    with pytest.raises(ValueError, match=f"^{re.escape(expected)}$"):
        tr.check_feasible(path).raise_if_infeasible()


def test_the_out_of_reach_message_says_closer_inside_the_inner_bound():
    # Past the shoulder with the tool upright: the wrist centre passes within |L1 - L2| of it.
    path = tr.PolylinePath(((-0.01, L3), (0.01, L3)))
    times, distance = wrist_distances(path, 0.01)
    k = int(np.argmin(distance))
    expected = (
        f"infeasible trajectory: out of reach at t=0.00 to {path.duration:.2f} s ({times.size} of {times.size} "
        f"samples, every 0.01 s), the worst at t={times[k]:.2f} s: the wrist centre {distance[k]:.4f} m from the "
        f"shoulder, {(abs(L1 - L2) - distance[k]) * 1e3:.1f} mm closer than the arm's reach of {abs(L1 - L2):.4f} "
        f"to {L1 + L2:.4f} m"
    )
    with pytest.raises(ValueError, match=f"^{re.escape(expected)}$"):
        tr.check_feasible(path).raise_if_infeasible()


def test_when_lists_the_stretches_of_samples():
    times = np.arange(12) * 0.5
    assert _when(np.arange(12) == 3, times, 0.5) == "t=1.50 s (1 of 12 samples, every 0.5 s)"
    mask = np.array([1, 1, 0, 1, 0, 0, 1, 1, 1, 0, 1, 1], bool)
    assert _when(mask, times, 0.5) == (
        "t=0.00 to 0.50 s, t=1.50 s, t=3.00 to 4.00 s and 1 more stretch (8 of 12 samples, every 0.5 s)"
    )
    assert _when(np.arange(12) % 2 == 0, times, 0.5).endswith(
        "t=2.00 s and 3 more stretches (6 of 12 samples, every 0.5 s)"
    )
    assert _when(mask[:9], times[:9], 0.5) == (
        "t=0.00 to 0.50 s, t=1.50 s and t=3.00 to 4.00 s (6 of 9 samples, every 0.5 s)"
    )


def test_accepts_the_lab_circle_and_blended_circles():
    for name in ("circle", "blended_circles"):
        report = tr.check_feasible(tr.preset(name))
        assert report.ok, report.problems
        report.raise_if_infeasible()
        # the far point of the wrist circle: L1 + L2 - (|c_wrist| + r), with c_wrist = (0.6, 0.35 - L3)
        expected = L1 + L2 - (math.hypot(0.6, 0.35 - L3) + 0.2)
        assert report.min_reach_margin.value == pytest.approx(expected, abs=1e-5)  # sampled: 2.0e-6 here
        assert report.min_sigma.value > kinematics.NEAR_SINGULAR_SIGMA
        assert report.min_joint_margin.value > 0.0
        assert 0.0 < report.max_torque_ratio.value < 1.0


@pytest.mark.parametrize("name", tr.PRESET_NAMES + tr.JOINT_PRESET_NAMES)
def test_every_preset_is_feasible(name):
    report = tr.check_feasible(tr.preset(name))
    assert report.ok, report.problems
    assert report.times[0] == 0.0 and report.times[-1] == pytest.approx(tr.preset(name).duration)
    assert np.all(np.isfinite(report.torque)) and np.all(report.reach_margin >= -1e-12)
    assert report.max_abs_torque.value == pytest.approx(
        report.max_torque_ratio.value * torque_limits()[report.max_torque_ratio.joint]
    )


def test_b1_passes_a_singular_configuration_yet_is_feasible_in_joint_space():
    report = tr.check_feasible(tr.lab_via_point_spline())
    # q_b = (-pi/4, pi/2, 0) stretches the arm: the wrist is on the edge of the reach
    assert report.min_sigma.value < 1e-9 and report.min_sigma.time == pytest.approx(2.5)
    assert abs(report.min_reach_margin.value) < 1e-12
    assert report.ok


def test_torques_equal_the_gravity_load_for_a_hold():
    q = np.array(tr.APPROACH_CONFIGURATION)
    hold = tr.min_duration_spline(q, q)
    report = tr.check_feasible(hold)
    model = load_model()
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(report.torque[0], data.qfrc_bias, atol=1e-9)  # at rest: gravity only


def test_torques_of_a_task_trajectory_match_the_joint_motion():
    # Independent route: IK by finite differences of the joint path instead of J^-1.
    circle = tr.preset("circle")
    report = tr.check_feasible(circle, dt=0.5)
    model = load_model()
    data = mujoco.MjData(model)
    h = 1e-4
    for k, t in enumerate(report.times[1:-1], start=1):
        q_m, q_0, q_p = (kinematics.inverse(circle.sample(s)[0]) for s in (t - h, t, t + h))
        data.qpos[:], data.qvel[:], data.qacc[:] = q_0, (q_p - q_m) / (2 * h), (q_p - 2 * q_0 + q_m) / h**2
        mujoco.mj_inverse(model, data)
        # Central differences of the IK with h = 1e-4 s: 4.4e-7 Nm from the analytic derivatives here.
        np.testing.assert_allclose(report.torque[k], data.qfrc_inverse, rtol=0, atol=5e-6)


def test_rejects_too_much_torque():
    fast = tr.Circle(angular_velocity=6.0)  # about a turn per second
    report = tr.check_feasible(fast)
    assert not report.ok and report.max_torque_ratio.value > 1.0
    worst = report.max_abs_torque
    limit = torque_limits()[worst.joint]
    with pytest.raises(
        ValueError, match=rf"torque of joint {worst.joint + 1} exceeds its limit of {limit:.1f} Nm at t="
    ):
        report.raise_if_infeasible()
    assert report.problems[-1].endswith(f"the worst at t={worst.time:.2f} s: {worst.value:.1f} Nm")


def test_a_heavier_payload_needs_more_torque():
    circle = tr.preset("circle")
    light = tr.check_feasible(circle)
    heavy = tr.check_feasible(circle, model=load_model(payload=5.0))
    assert heavy.max_torque_ratio.value > light.max_torque_ratio.value


def test_a_torque_that_overflows_is_named_as_such_not_as_a_singularity():
    # A payload of 1e308 kg overflows the inverse dynamics to inf on a path J inverts everywhere.
    report = tr.check_feasible(tr.preset("circle"), model=load_model(payload=1e308))
    assert not report.ok
    assert not any("singular" in p for p in report.problems)
    assert report.problems == (
        "torque is not finite at t=0.00 to 5.00 s (501 of 501 samples, every 0.01 s): the model's inverse "
        "dynamics overflow (a mass or inertia too large for float64)",
    )


def test_rejects_leaving_a_joint_range():
    hi = joint_ranges()[2, 1]
    move = tr.min_duration_spline((0, 0, 0), (0, 0, hi + 0.2))
    report = tr.check_feasible(move)
    assert not report.ok
    assert report.min_joint_margin.joint == 2 and report.min_joint_margin.value == pytest.approx(-0.2, abs=1e-12)
    with pytest.raises(
        ValueError, match=r"joint 3 leaves its range \[-1\.7453, 1\.7453\] rad at t=.* 0\.2000 rad above"
    ):
        report.raise_if_infeasible()
    assert (
        f"the worst at t={move.duration:.2f} s: q3 = {hi + 0.2:.4f} rad, 0.2000 rad above the range"
        in report.problems[0]
    )
    # joint-limit forces are not counted as motor torque
    assert report.max_torque_ratio.value < 1.0


def test_a_path_behind_the_shoulder_is_judged_on_its_joint_angles_within_a_turn():
    # Its start q = (-1.7, -1.3, 0.7) is in every joint's range; inverse kinematics returned
    # (4.58, -1.3, -5.58), a turn away, and the check rejected joint 3 at -5.70 rad.
    circle = tr.Circle(center=(-0.40, -0.06), radius=0.03, orientation=-2.15, angular_velocity=0.5)
    report = tr.check_feasible(circle)
    assert report.ok, report.problems


def test_rejects_a_path_near_a_singularity():
    # the tool pointing forward (alpha = pi/2) on the x axis, out to 0.1 mm short of the full
    # stretch L1 + L2 + L3: the whole arm becomes collinear, the translational sigma -> 0
    end = L1 + L2 + L3 - 1e-4
    report = tr.check_feasible(tr.PolylinePath(((0.9, 0.0), (end, 0.0)), orientation=math.pi / 2))
    assert not report.ok and report.min_sigma.value < kinematics.NEAR_SINGULAR_SIGMA
    assert report.min_sigma.time == pytest.approx(report.times[-1])
    assert any(
        p.startswith("near a singularity at t=")
        and p.endswith(
            f"the worst at t={report.times[-1]:.2f} s: the smallest singular value of J is "
            f"{report.min_sigma.value:.4g} m/rad, below the threshold {kinematics.NEAR_SINGULAR_SIGMA:g} m/rad"
        )
        for p in report.problems
    )


def test_report_arrays_are_read_only_and_inputs_validated():
    report = tr.check_feasible(tr.preset("line"), dt=0.1)
    for name in ("times", "reach_margin", "sigma", "joint_margin", "torque", "torque_limits"):
        array = getattr(report, name)
        with pytest.raises(ValueError, match="read-only"):
            array[(0,) * array.ndim] = 1.0
    np.testing.assert_array_equal(report.times, tr.sample_times(tr.preset("line").duration, 0.1))
    with pytest.raises(ValueError, match=exactly("dt must be a finite number > 0 [s], got 0.0")):
        tr.check_feasible(tr.preset("line"), dt=0.0)
    with pytest.raises(ValueError, match=exactly("elbow must be one of ['down', 'up'], got 'left'")):
        tr.check_feasible(tr.preset("line"), elbow="left")
    assert "ok" in report.summary()


class _NaNBetween:
    """The C1 circle, its position NaN over t in [1, 1.1] s (between the env's few checked times)."""

    space, duration = "task", 5.0

    def sample(self, t):
        p, dp, ddp = tr.preset("circle").sample(t)
        return np.where(((np.asarray(t) >= 1.0) & (np.asarray(t) <= 1.1))[..., None], np.nan, p), dp, ddp


def test_a_non_finite_sample_is_named_not_read_as_out_of_reach():
    # Before: "out of reach at t=1.00 to 1.10 s ..., the worst at t=nan s: the wrist centre nan m ...".
    with pytest.raises(
        ValueError, match=exactly("trajectory.sample(t) must be finite, got p=[nan, nan, nan] at t=1 s")
    ):
        tr.check_feasible(_NaNBetween())


def test_sample_times_include_both_ends():
    np.testing.assert_allclose(tr.sample_times(0.25, 0.1), [0.0, 0.1, 0.2, 0.25])
    np.testing.assert_allclose(tr.sample_times(0.3, 0.1), [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_array_equal(tr.sample_times(0.0, 0.01), [0.0])


class _NoSpace:
    """The C1 circle's duration and sample, without a space."""

    duration = 5.0

    def sample(self, t):
        return tr.preset("circle").sample(t)


class _Cartesian(_NoSpace):
    space = "cartesian"


def test_a_trajectory_without_the_protocol_is_told_what_it_lacks_as_the_env_tells_it():
    with pytest.raises(
        ValueError,
        match=exactly("check_feasible needs a trajectory with duration, space and sample(t); _NoSpace has no 'space'"),
    ):
        tr.check_feasible(_NoSpace())
    with pytest.raises(
        ValueError, match=exactly("check_feasible tracks joint or task-space trajectories, got space='cartesian'")
    ):
        tr.check_feasible(_Cartesian())
