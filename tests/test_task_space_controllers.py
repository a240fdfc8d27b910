"""The task-space laws: OSC against a MuJoCo reference, the task inertia near singularities,
closed-loop tracking on the plant; the Jacobian-transpose law."""

from __future__ import annotations

import math

import numpy as np
import pytest
from controller_references import (
    SEED_KP,
    SEED_KV,
    closed_loop,
    mujoco_terms,
    osc_reference,
    reaching_the_angle_itself,
    rms,
    states_near,
    wrap,
)
from stubs import Fixed

from controllers import (
    JacobianTransposeController,
    OperationalSpaceController,
    OSCConfig,
    damped_inverse,
    damped_task_inertia,
)
from puma_env import kinematics
from puma_env.model import load_model, torque_limits
from puma_env.trajectories import APPROACH_CONFIGURATION, preset


@pytest.mark.parametrize("friction", [False, True])
def test_osc_torque_equals_mujoco_reference(circles, friction):
    ctrl = OperationalSpaceController(OSCConfig(friction_compensation=friction))
    ctrl.reset(circles)
    for t, q, dq in states_near(circles, [0.7, 6.3, 12.0, 17.5], np.random.default_rng(2)):
        expected = osc_reference(t, q, dq, circles, friction=friction)
        assert np.all(np.abs(expected) < torque_limits())
        # Two computations of the same law: 5.0e-10 Nm (9.3e-11 relative) apart at most here.
        np.testing.assert_allclose(ctrl(t, q, dq), expected, rtol=1e-9, atol=5e-9)
        assert not ctrl.saturated.any()


def test_task_inertia_is_the_exact_inverse_away_from_singularities(circles):
    ctrl = OperationalSpaceController()
    model = load_model()
    configurations = [np.zeros(3), np.array(APPROACH_CONFIGURATION)]
    configurations += [kinematics.inverse(circles.sample(t)[0]) for t in np.linspace(0.0, 20.0, 9)]
    for q in configurations:
        mass, _, _, jac = mujoco_terms(q, np.zeros(3), model)
        exact = np.linalg.inv(jac @ np.linalg.solve(mass, jac.T))
        lam = ctrl.task_inertia(q)
        assert np.linalg.norm(lam - exact) <= 1e-9 * np.linalg.norm(exact)


def test_damping_leaves_regular_poses_alone_and_stays_finite_at_a_singularity(circles):
    # A floor just below the smallest eigenvalue keeps Lambda exact: the same torque as the default.
    t, q, dq = states_near(circles, [6.3], np.random.default_rng(3))[0]
    mass, _, _, jac = mujoco_terms(q, dq)
    smallest = np.linalg.eigvalsh(jac @ np.linalg.solve(mass, jac.T))[0]
    fast, damped = (
        OperationalSpaceController(),
        OperationalSpaceController(OSCConfig(singularity_damping=0.99 * smallest)),
    )
    fast.reset(circles)
    damped.reset(circles)
    np.testing.assert_allclose(damped(t, q, dq), fast(t, q, dq), rtol=1e-9, atol=1e-9)

    singular = np.array([math.pi / 2, -math.pi / 2, 0.0])  # the seed's A4 ii)
    ctrl = OperationalSpaceController()
    lam = ctrl.task_inertia(singular)
    assert np.all(np.isfinite(lam))
    assert np.linalg.eigvalsh(lam).max() <= 1.0 / ctrl.config.singularity_damping * (1 + 1e-9)
    ctrl.reset(Fixed(tuple(kinematics.forward(singular) + np.array([0.01, 0.01, 0.0]))))
    tau = ctrl(0.0, singular, np.array([0.1, -0.1, 0.05]))
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= torque_limits())


def test_damped_task_inertia_is_the_damped_inverse_on_every_pose():
    """J^-T M J^-1 where certified and the eigen-decomposition elsewhere agree, whichever path a row
    takes: eigenvalues of J M^-1 J^T well above, just above, below the floor, and zero (J singular)."""
    rng = np.random.default_rng(8)
    floor = 1e-4
    spectra = [(0.5, 0.1, 0.01), (1.0, 0.5, 1.001 * floor), (0.3, 0.2, 0.999 * floor), (0.2, 1e-6, 0.0)]
    spectra.append((2.0, 1.0, 2.5e-3))
    # A = J M^-1 J^T = V diag(sigma) V^T from M = L L^T and J = V diag(sqrt(sigma)) W^T L^T (W orthogonal).
    v, w = (np.linalg.qr(rng.normal(size=(len(spectra), 3, 3)))[0] for _ in range(2))
    g = rng.normal(size=(len(spectra), 3, 3))
    mass = g @ g.swapaxes(-1, -2) + np.eye(3)  # symmetric positive definite
    chol = np.linalg.cholesky(mass)
    jac = v @ (np.sqrt(spectra)[:, :, None] * w.swapaxes(-1, -2)) @ chol.swapaxes(-1, -2)
    a = jac @ np.linalg.solve(mass, jac.swapaxes(-1, -2))
    np.testing.assert_allclose(np.linalg.eigvalsh(a), np.sort(spectra, axis=1), atol=1e-12)
    expected = damped_inverse(0.5 * (a + a.swapaxes(-1, -2)), floor)
    lam = damped_task_inertia(jac, mass, floor)
    np.testing.assert_allclose(lam[[0, 1, 4]], np.linalg.inv(a[[0, 1, 4]]), rtol=1e-9)
    np.testing.assert_allclose(lam, expected, rtol=1e-9, atol=1e-7)  # 6.4e-9 apart here
    assert np.linalg.eigvalsh(lam).max() <= 1 / floor * (1 + 1e-9)
    # Without the singular row, every row but the one below the floor takes the certified path.
    regular = [0, 1, 2, 4]
    np.testing.assert_allclose(damped_task_inertia(jac[regular], mass[regular], floor), expected[regular], rtol=1e-9)
    # An exactly singular J (a zero row: LAPACK's inverse refuses the batch) sends all rows the damped way.
    jac[3, 2] = 0.0
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.inv(jac)
    a = jac @ np.linalg.solve(mass, jac.swapaxes(-1, -2))
    np.testing.assert_allclose(
        damped_task_inertia(jac, mass, floor), damped_inverse(0.5 * (a + a.swapaxes(-1, -2)), floor), rtol=1e-12
    )


def test_osc_tracks_blended_circles_and_friction_compensation_helps(circles):
    q0 = kinematics.inverse(circles.sample(0.0)[0])
    plain, plain_saturated, _ = closed_loop(OperationalSpaceController(), circles, circles.duration, q0)
    comp, comp_saturated, _ = closed_loop(
        OperationalSpaceController(OSCConfig(friction_compensation=True)), circles, circles.duration, q0
    )
    assert rms(plain[:200]) <= 1e-3  # the first 2 s
    assert rms(plain) <= 1e-3 and plain_saturated == 0  # the target on C4
    assert rms(comp) <= 0.05e-3 and comp_saturated == 0
    assert rms(comp) < 0.2 * rms(plain)


def test_osc_holds_the_end_pose_after_the_trajectory(circles):
    # C1 ends moving; after its duration the trajectory (and so the controller) holds the end.
    circle = preset("circle")
    q0 = kinematics.inverse(circle.sample(0.0)[0])
    errors, _, qs = closed_loop(OperationalSpaceController(), circle, circle.duration + 1.0, q0)
    end = kinematics.forward(qs[-1])[:2]
    np.testing.assert_allclose(end, circle.sample(circle.duration)[0][:2], atol=5e-4)  # 4.5e-5 m here
    assert errors[-1] < 1e-3


# --- Jacobian transpose -------------------------------------------------------------------------


def test_jacobian_transpose_law_and_loop(circles):
    ctrl = JacobianTransposeController()
    ctrl.reset(circles)
    model = load_model()
    for t, q, dq in states_near(circles, [1.0, 9.0], np.random.default_rng(4)):
        _, gravity, x, jac = mujoco_terms(q, np.zeros(3), model)
        xd, dxd, _ = circles.sample(t)
        error = xd - x
        error[2] = wrap(error[2])
        expected = jac.T @ (np.array(SEED_KP) * error + np.array(SEED_KV) * (dxd - jac @ dq)) + gravity
        np.testing.assert_allclose(ctrl(t, q, dq), expected, rtol=1e-10, atol=1e-10)
    q0 = kinematics.inverse(circles.sample(0.0)[0])
    # The first 2 s of C4: the drag shows as well (the RMS ratio is about 29 here, 43 over 5 s).
    jt_errors, _, _ = closed_loop(JacobianTransposeController(), circles, 2.0, q0, frame_skip=1)
    osc_errors, _, _ = closed_loop(OperationalSpaceController(), circles, 2.0, q0, frame_skip=1)
    # No inertia model and no feedforward: a spring-damper dragged along the path.
    assert 10 * rms(osc_errors) < rms(jt_errors) < 0.05


def test_osc_wraps_the_tool_angle_error_across_pi():
    """Tool pointing down, alpha = -pi + 0.01, target alpha_d = pi - 0.01: the error is -0.02 rad
    (wrapped), not 2 pi - 0.02."""
    q = reaching_the_angle_itself(np.array([0.6, 0.35, -math.pi + 0.01]))
    target = Fixed((0.6, 0.35, math.pi - 0.01))
    ctrl = OperationalSpaceController()
    ctrl.reset(target)
    expected = osc_reference(0.0, q, np.zeros(3), target)
    assert np.all(np.abs(expected) < torque_limits())
    for turns in (0, 1, -1):  # the same pose with joint 3 a turn round: the same torque
        tau = ctrl(0.0, q + np.array([0.0, 0.0, 2.0 * math.pi * turns]), np.zeros(3))
        np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=5e-9)


def test_damped_task_inertia_below_the_floor_has_eigenvalues_sigma_over_floor_squared():
    """Independent of damped_inverse: Lambda's eigenvalues are sigma / max(sigma^2, floor^2) of
    A = J M^-1 J^T; a zero eigenvalue of A (a singular J) gets no task inertia at all."""
    rng = np.random.default_rng(8)
    floor = 1e-4
    spectra = np.array([(0.3, 0.2, 0.999 * floor), (0.2, 1e-6, 0.0)])
    v, w = (np.linalg.qr(rng.normal(size=(2, 3, 3)))[0] for _ in range(2))
    g = rng.normal(size=(2, 3, 3))
    mass = g @ g.swapaxes(-1, -2) + np.eye(3)
    chol = np.linalg.cholesky(mass)
    jac = v @ (np.sqrt(spectra)[:, :, None] * w.swapaxes(-1, -2)) @ chol.swapaxes(-1, -2)
    lam = damped_task_inertia(jac, mass, floor)
    expected = np.sort(spectra / np.maximum(spectra**2, floor**2), axis=1)
    np.testing.assert_allclose(np.linalg.eigvalsh(lam), expected, rtol=1e-6, atol=1e-6)
    # The singular direction of row 1 (the eigenvector of A with eigenvalue 0) gets no force.
    np.testing.assert_allclose(lam[1] @ v[1][:, 2], 0.0, atol=1e-6)


def test_jacobian_transpose_wraps_the_tool_angle_error_a_tracker_measures_a_turn_off():
    """A tip measured at alpha + 2 pi is the same tip: the torque is the one without the tracker."""
    q = kinematics.inverse(np.array([0.6, 0.35, 0.3])) + 1e-3
    dq = np.array([0.01, -0.02, 0.03])
    ctrl = JacobianTransposeController()
    ctrl.reset(Fixed((0.6, 0.35, 0.3)))
    turned = kinematics.forward(q) + np.array([0.0, 0.0, 2 * math.pi])
    tau = ctrl(0.0, q, dq, tip_pose=turned, tip_velocity=kinematics.jacobian(q) @ dq)
    np.testing.assert_allclose(tau, ctrl(0.0, q, dq), rtol=1e-9, atol=1e-9)


def test_osc_closes_its_pose_loop_on_a_trackers_tip():
    """A tip measured d off the model's: the torque of a target d nearer, without the tracker."""
    target, offset = np.array([0.6, 0.35, 0.3]), np.array([0.002, -0.001, 0.004])
    q, dq = kinematics.inverse(target) + 1e-3, np.array([0.01, -0.02, 0.03])
    tracked, plain = OperationalSpaceController(), OperationalSpaceController()
    tracked.reset(Fixed(tuple(target)))
    plain.reset(Fixed(tuple(target - offset)))
    tip = kinematics.forward(q) + offset
    tau = tracked(0.0, q, dq, tip_pose=tip, tip_velocity=kinematics.jacobian(q) @ dq)
    np.testing.assert_allclose(tau, plain(0.0, q, dq), rtol=1e-9, atol=1e-9)
