"""The controllers package: control laws against MuJoCo references, Lambda near singularities,
closed-loop tracking on the plant (plain MuJoCo, no env), saturation, configs, model separation."""

from __future__ import annotations

import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
from stubs import Fixed

from controllers import (
    CONFIG_DIR,
    CONTROLLER_NAMES,
    JacobianTransposeController,
    JointSplineController,
    JTConfig,
    NominalModel,
    ObserverOSC,
    OperationalSpaceController,
    OSCConfig,
    OSCObserverConfig,
    SplinePDConfig,
    TorqueController,
    damped_inverse,
    damped_task_inertia,
    load_controller_config,
    make_controller,
    task_to_joint_spline,
    torques_to_action,
)
from puma_env import kinematics
from puma_env import model as puma_model
from puma_env.model import load_model, set_payload, torque_limits
from puma_env.trajectories import (
    APPROACH_CONFIGURATION,
    min_duration_spline,
    preset,
    via_point_spline,
)

SEED_KP = (2500.0, 1500.0, 400.0)  # the seed's Table 3
SEED_KV = (20.0, 100.0, 40.0)
FRAME_SKIP = 10  # 1 ms physics, 100 Hz control, torque held for 10 ms


@pytest.fixture(scope="module")
def circles():
    return preset("blended_circles")


# --- references computed here from MuJoCo ---------------------------------------------------


def mujoco_terms(q: np.ndarray, dq: np.ndarray, model: mujoco.MjModel | None = None):
    """M, qfrc_bias, task x, J (rows world x, world z, rotation about y) on a fresh MjData."""
    model = load_model() if model is None else model
    data = mujoco.MjData(model)
    data.qpos[:] = q
    data.qvel[:] = dq
    mujoco.mj_forward(model, data)
    mass = np.zeros((3, 3))
    mujoco.mj_fullM(model, data, mass)
    site = model.site("tip").id
    pose = np.array([data.site_xpos[site][0], data.site_xpos[site][2], q.sum()])
    return mass, data.qfrc_bias.copy(), pose, site_jacobian(model, q)


def site_jacobian(model: mujoco.MjModel, q: np.ndarray) -> np.ndarray:
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    jacp, jacr = np.zeros((3, 3)), np.zeros((3, 3))
    mujoco.mj_jacSite(model, data, jacp, jacr, model.site("tip").id)
    return np.array([jacp[0], jacp[2], jacr[1]])


def jacobian_dot_fd(model: mujoco.MjModel, q: np.ndarray, dq: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """dJ/dt along dq by central differences of mj_jacSite."""
    return (site_jacobian(model, q + h * dq) - site_jacobian(model, q - h * dq)) / (2 * h)


def wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def osc_reference(t, q, dq, trajectory, kp=SEED_KP, kv=SEED_KV, friction=False):
    model = load_model()
    mass, bias, x, jac = mujoco_terms(q, dq, model)
    jdot = jacobian_dot_fd(model, q, dq)
    xd, dxd, ddxd = trajectory.sample(t)
    error = xd - x
    error[2] = wrap(error[2])
    accel = ddxd + np.array(kv) * (dxd - jac @ dq) + np.array(kp) * error - jdot @ dq
    lam = np.linalg.inv(jac @ np.linalg.inv(mass) @ jac.T)
    tau = jac.T @ lam @ accel + bias
    if friction:
        tau += model.dof_damping * dq + model.dof_frictionloss * np.tanh(dq / 0.01)
    return tau


def states_near(trajectory, times, rng):
    """(t, q, dq) near the path: inverse kinematics plus small offsets, so that no torque clips."""
    out = []
    for t in times:
        p, dp, _ = trajectory.sample(t)
        q = kinematics.inverse(p) + rng.normal(0.0, 2e-3, 3)
        dq = np.linalg.solve(kinematics.jacobian(q), dp) + rng.normal(0.0, 0.05, 3)
        out.append((float(t), q, dq))
    return out


def closed_loop(controller, trajectory, duration, q0, plant=None, frame_skip=FRAME_SKIP):
    """Run the controller on the plant with plain MuJoCo; per step the tip error [m] (task
    trajectories) or the joint error [rad] (joint ones), and the number of saturated steps."""
    plant = load_model() if plant is None else plant
    data = mujoco.MjData(plant)
    data.qpos[:] = q0
    mujoco.mj_forward(plant, data)
    controller.reset(trajectory)
    steps = round(duration / (frame_skip * plant.opt.timestep))
    times, qs, saturated = np.empty(steps), np.empty((steps, 3)), 0
    for k in range(steps):
        data.ctrl[:] = controller(data.time, data.qpos.copy(), data.qvel.copy())
        saturated += bool(controller.saturated.any())
        mujoco.mj_step(plant, data, nstep=frame_skip)
        times[k], qs[k] = data.time, data.qpos
    desired = trajectory.sample(times)[0]
    if trajectory.space == "task":
        errors = np.linalg.norm(kinematics.forward(qs)[:, :2] - desired[:, :2], axis=1)
    else:
        errors = np.abs(qs - desired).max(axis=1)
    return errors, saturated, qs


def rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(values**2)))


# --- the nominal model and the kinematics it shares with the env -----------------------------


def test_nominal_model_matches_mj_forward():
    nominal = NominalModel()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, dq = rng.uniform(-1.0, 1.0, 3), rng.uniform(-2.0, 2.0, 3)
        mass, bias, _, _ = mujoco_terms(q, dq)
        np.testing.assert_allclose(nominal.mass_matrix(q), mass, rtol=0, atol=1e-12)
        np.testing.assert_allclose(nominal.bias(q, dq), bias, rtol=0, atol=1e-12)
        np.testing.assert_allclose(nominal.gravity(q), mujoco_terms(q, np.zeros(3))[1], rtol=0, atol=1e-12)
    # Armature is in M: at q = 0 M[2, 2] is the wrist's 0.179 plus its link inertia.
    assert nominal.mass_matrix(np.zeros(3))[2, 2] > 0.179
    dq = np.array([0.5, -0.005, 0.0])
    expected = np.array([10.0, 5.0, 0.5]) * dq + np.array([2.5, 1.2, 0.1]) * np.tanh(dq / 0.01)
    np.testing.assert_allclose(nominal.friction(dq), expected, rtol=1e-12)


@pytest.mark.parametrize("payload", [0.0, 1.7])
def test_batched_dynamics_match_mj_fullm_and_mj_rne(payload):
    """The numpy chain over a batch against MuJoCo's own M and bias, env by env (a payload is one
    more body of the chain: a model that has one gets it right too)."""
    model = load_model(payload=payload)
    nominal = NominalModel(model)
    rng = np.random.default_rng(11)
    q, dq = rng.uniform(-2.0, 2.0, (16, 3)), rng.uniform(-4.0, 4.0, (16, 3))
    mass, bias = nominal.dynamics(q, dq)
    assert mass.shape == (16, 3, 3) and bias.shape == (16, 3)
    data = mujoco.MjData(model)
    for k in range(16):
        data.qpos[:], data.qvel[:] = q[k], dq[k]
        mujoco.mj_forward(model, data)
        expected = np.zeros((3, 3))
        mujoco.mj_fullM(model, data, expected)
        rne = np.zeros(3)
        mujoco.mj_rne(model, data, 0, rne)
        np.testing.assert_allclose(mass[k], expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(bias[k], rne, rtol=0, atol=1e-12)


def test_nominal_model_rejects_a_non_planar_chain():
    spec = mujoco.MjSpec.from_file(str(puma_model.MODEL_XML))
    spec.joint("q2").axis = [0.0, 0.0, 1.0]
    with pytest.raises(ValueError, match=re.escape("must be a chain of hinges about world y")):
        NominalModel(spec.compile())


def test_jacobians_match_finite_differences():
    """J = dx/dq and J-dot of ``puma_env.kinematics`` (what the controllers use), and the nominal
    model's centre-of-mass Jacobians, against central differences over a batch."""
    rng = np.random.default_rng(1)
    q, dq = rng.uniform(-2.0, 2.0, (8, 3)), rng.uniform(-3.0, 3.0, (8, 3))
    h = 1e-6
    steps = h * np.eye(3)
    fd_jac = np.stack(
        [(kinematics.forward(q + steps[k]) - kinematics.forward(q - steps[k])) / (2 * h) for k in range(3)], axis=-1
    )
    np.testing.assert_allclose(kinematics.jacobian(q), fd_jac, atol=1e-8)
    fd_jdot = (kinematics.jacobian(q + h * dq) - kinematics.jacobian(q - h * dq)) / (2 * h)
    np.testing.assert_allclose(kinematics.jacobian_dot(q, dq), fd_jdot, atol=1e-7)
    nominal = NominalModel()

    def centres(qs):
        _, _, ex, ez = nominal.com_jacobians(qs)
        return np.stack([ex.sum(-1), ez.sum(-1)], axis=-1)  # (..., bodies, 2)

    jac_x, jac_z, _, _ = nominal.com_jacobians(q)
    fd_com = np.stack([(centres(q + steps[k]) - centres(q - steps[k])) / (2 * h) for k in range(3)], axis=-1)
    np.testing.assert_allclose(np.stack([jac_x, jac_z], axis=-2), fd_com, atol=1e-8)


# --- OSC ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("friction", [False, True])
def test_osc_torque_equals_mujoco_reference(circles, friction):
    ctrl = OperationalSpaceController(OSCConfig(friction_compensation=friction))
    ctrl.reset(circles)
    for t, q, dq in states_near(circles, [0.7, 6.3, 12.0, 17.5], np.random.default_rng(2)):
        expected = osc_reference(t, q, dq, circles, friction=friction)
        assert np.all(np.abs(expected) < torque_limits())
        np.testing.assert_allclose(ctrl(t, q, dq), expected, rtol=1e-7, atol=1e-7)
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
    np.testing.assert_allclose(lam, expected, rtol=1e-9, atol=1e-6)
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
    np.testing.assert_allclose(end, circle.sample(circle.duration)[0][:2], atol=1e-3)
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
    jt_errors, _, _ = closed_loop(JacobianTransposeController(), circles, 5.0, q0, frame_skip=1)
    osc_errors, _, _ = closed_loop(OperationalSpaceController(), circles, 5.0, q0, frame_skip=1)
    # No inertia model and no feedforward: a spring-damper dragged along the path.
    assert 10 * rms(osc_errors) < rms(jt_errors) < 0.05


# --- spline PD ----------------------------------------------------------------------------------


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
    with pytest.raises(ValueError, match=re.escape("knot_spacing must be a finite time > 0 [s], got 0.0")):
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
    config, nominal = SplinePDConfig(), NominalModel()
    gains = np.hstack([np.diag(config.kp), np.diag(config.kv)])
    configurations = [np.zeros(3), np.array(APPROACH_CONFIGURATION)]
    configurations += [kinematics.inverse(circles.sample(t)[0]) for t in (0.0, 4.0, 8.0, 12.0)]
    for q in configurations:
        phi, gamma = zoh_transition(nominal.mass_matrix(q), nominal.viscous, 0.01)
        assert np.abs(np.linalg.eigvals(phi - gamma @ gains)).max() < 0.9


# --- saturation, inputs, separation from the plant ----------------------------------------------


def test_torques_are_clipped_and_saturation_reported():
    far = Fixed(tuple(kinematics.forward(np.array([0.8, -0.5, 1.2]))))  # reachable, far from q = 0
    q, dq = np.zeros(3), np.zeros(3)
    limits = torque_limits()
    for ctrl in (OperationalSpaceController(), JacobianTransposeController(), JointSplineController()):
        ctrl.reset(far)
        tau = ctrl(0.0, q, dq)
        assert np.all(np.abs(tau) <= limits)
        assert ctrl.saturated.dtype == bool and ctrl.saturated.shape == (3,)
        assert ctrl.saturated.any()
        np.testing.assert_array_equal(np.abs(tau[ctrl.saturated]), limits[ctrl.saturated])
        assert np.all(np.abs(tau[~ctrl.saturated]) < limits[~ctrl.saturated])
        assert isinstance(ctrl, TorqueController)


def test_torques_to_action():
    limits = torque_limits()
    action = torques_to_action(np.array([78.2, -200.0, 20.1]), limits)
    assert action.dtype == np.float32
    np.testing.assert_allclose(action, [0.5, -1.0, 1.0], rtol=1e-7)
    with pytest.raises(ValueError, match=re.escape("tau must be 3 finite torques [Nm], got array([1., 2.])")):
        torques_to_action(np.array([1.0, 2.0]), limits)


def test_inputs_are_checked(circles):
    ctrl = OperationalSpaceController()
    with pytest.raises(RuntimeError, match=re.escape("call OperationalSpaceController.reset(trajectory) first")):
        ctrl(0.0, np.zeros(3), np.zeros(3))
    ctrl.reset(circles)
    with pytest.raises(ValueError, match=re.escape("q must have shape (3,) [rad], got shape (2,)")):
        ctrl(0.0, np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match=re.escape("dq must be finite [rad/s], got array([ 0., nan,  0.])")):
        ctrl(0.0, np.array([0.0, 1.1, -1.1]), np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match=re.escape("OperationalSpaceController tracks task-space trajectories")):
        ctrl.reset(min_duration_spline(np.zeros(3), APPROACH_CONFIGURATION))


def test_controllers_never_touch_the_plant(circles):
    t, q, dq = states_near(circles, [3.0], np.random.default_rng(5))[0]
    before = [OperationalSpaceController(), JacobianTransposeController(), JointSplineController()]
    plant = load_model(payload=2.0, friction_scale=1.5)
    data = mujoco.MjData(plant)
    data.qpos[:], data.qvel[:] = q, dq
    mujoco.mj_step(plant, data, nstep=5)
    snapshot = {name: getattr(data, name).copy() for name in ("qpos", "qvel", "qacc", "qfrc_bias", "ctrl")}
    after = [OperationalSpaceController(), JacobianTransposeController(), JointSplineController()]
    # A nominal model built from the plant's model is a copy: later edits do not reach it.
    from_plant = NominalModel(plant)
    gravity = from_plant.gravity(q)
    set_payload(plant, 5.0)
    np.testing.assert_array_equal(from_plant.gravity(q), gravity)
    for first, second in zip(before, after, strict=True):
        first.reset(circles)
        second.reset(circles)
        np.testing.assert_array_equal(first(t, data.qpos, data.qvel), second(t, data.qpos, data.qvel))
    for name, value in snapshot.items():
        np.testing.assert_array_equal(getattr(data, name), value)


# --- the batch ----------------------------------------------------------------------------------


def batch_controllers():
    return [
        OperationalSpaceController(),
        OperationalSpaceController(OSCConfig(friction_compensation=True)),
        JacobianTransposeController(),
        JointSplineController(),
    ]


def test_a_batch_equals_its_envs_one_by_one(circles):
    """(N, 3) states of envs on different paths and times give the rows of N single-env calls."""
    circle = preset("circle")
    trajectories = [circles, circle, circles, preset("blended_circles"), circle]
    times = np.array([0.7, 1.2, 6.3, 12.0, 3.3])
    rng = np.random.default_rng(7)
    states = [states_near(traj, [t], rng)[0] for traj, t in zip(trajectories, times, strict=True)]
    q = np.array([s[1] for s in states])
    dq = np.array([s[2] for s in states])
    for batched, single in zip(batch_controllers(), batch_controllers(), strict=True):
        batched.reset(trajectories)
        tau = batched(times, q, dq)
        assert tau.shape == (5, 3) and batched.saturated.shape == (5, 3)
        for k in range(5):
            single.reset(trajectories[k])
            np.testing.assert_allclose(tau[k], single(times[k], q[k], dq[k]), rtol=1e-12, atol=1e-10)
            assert single(times[k], q[k][None], dq[k][None]).shape == (1, 3)  # (1, 3) stays (1, 3)
        # One time for all: the same torques as the array of equal times.
        np.testing.assert_allclose(batched(2.0, q, dq), batched(np.full(5, 2.0), q, dq), rtol=0, atol=0)


def test_reset_of_some_envs(circles):
    circle = preset("circle")
    ctrl = JointSplineController()
    ctrl.reset([circles, circles, circles])
    # Equal paths share one joint spline, built once.
    assert ctrl.joint_trajectories[0] is ctrl.joint_trajectories[2]
    ctrl.reset(circle, env_ids=[1])
    assert ctrl.trajectories == (circles, circle, circles)
    assert ctrl.joint_trajectories[0] is ctrl.joint_trajectories[2] is not ctrl.joint_trajectories[1]
    q = np.tile(kinematics.inverse(circle.sample(0.0)[0]), (3, 1))
    single = JointSplineController()
    single.reset(circle)
    np.testing.assert_allclose(ctrl(0.0, q, np.zeros((3, 3)))[1], single(0.0, q[1], np.zeros(3)), atol=1e-12)
    with pytest.raises(ValueError, match=re.escape("env_ids must be a 1-d sequence of ints in [0, 3), got [3]")):
        ctrl.reset(circle, env_ids=[3])
    with pytest.raises(ValueError, match=re.escape("env_ids must not repeat, got [0, 0]")):
        ctrl.reset(circle, env_ids=[0, 0])
    with pytest.raises(ValueError, match=re.escape("3 trajectories for 2 env_ids")):
        ctrl.reset([circle, circle, circle], env_ids=[0, 1])
    with pytest.raises(RuntimeError, match=re.escape("reset(trajectories) without env_ids first")):
        JointSplineController().reset(circle, env_ids=[0])


def test_batch_inputs_are_checked(circles):
    ctrl = OperationalSpaceController()
    ctrl.reset([circles] * 4)
    q = np.tile(kinematics.inverse(circles.sample(0.0)[0]), (4, 1))
    with pytest.raises(ValueError, match=re.escape("q must have shape (N, 3) = (4, 3) [rad], got shape (3,)")):
        ctrl(0.0, q[0], np.zeros(3))
    with pytest.raises(ValueError, match=re.escape("t must be a float or an array of shape (4,) [s], got shape (2,)")):
        ctrl(np.zeros(2), q, np.zeros((4, 3)))
    dq = np.zeros((4, 3))
    dq[2, 1] = np.inf
    with pytest.raises(ValueError, match=re.escape("dq must be finite [rad/s] (env 2), got array([ 0., inf,  0.])")):
        ctrl(0.0, q, dq)
    with pytest.raises(ValueError, match=re.escape("t must be finite [s] (env 1), got nan")):
        ctrl(np.array([0.0, np.nan, 0.0, 0.0]), q, np.zeros((4, 3)))


def test_a_batch_through_a_singular_pose_stays_finite_and_within_limits(circles):
    singular = np.array([math.pi / 2, -math.pi / 2, 0.0])  # the seed's A4 ii)
    near = np.array([0.0, math.pi / 2, 0.01])  # A4 iii)
    q = np.stack([singular, near, kinematics.inverse(circles.sample(1.0)[0])])
    dq = np.array([[0.1, -0.1, 0.05], [0.0, 0.2, 0.0], [0.0, 0.0, 0.0]])
    for ctrl in batch_controllers():
        ctrl.reset([circles] * 3)
        tau = ctrl(np.array([1.0, 1.0, 1.0]), q, dq)
        assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= torque_limits())
    lam = OperationalSpaceController().task_inertia(q)
    assert lam.shape == (3, 3, 3) and np.linalg.eigvalsh(lam).max() <= 1e4 * (1 + 1e-9)


def test_torques_to_action_on_a_batch():
    limits = torque_limits()
    tau = np.array([[78.2, -200.0, 20.1], [0.0, 44.7, -10.05]])
    np.testing.assert_allclose(torques_to_action(tau, limits), [[0.5, -1.0, 1.0], [0.0, 0.5, -0.5]], rtol=1e-7)
    with pytest.raises(ValueError, match=re.escape("tau must be 3 finite torques [Nm]")):
        torques_to_action(np.array([[0.0, np.nan, 0.0]]), limits)


# --- configs ------------------------------------------------------------------------------------


def test_shipped_configs_load():
    assert sorted(p.stem for p in CONFIG_DIR.glob("*.yaml")) == sorted(CONTROLLER_NAMES)
    assert load_controller_config(CONFIG_DIR / "osc.yaml") == OSCConfig()
    assert load_controller_config(CONFIG_DIR / "osc_friction.yaml") == OSCConfig(friction_compensation=True)
    assert load_controller_config(CONFIG_DIR / "osc_observer.yaml") == OSCObserverConfig()
    assert load_controller_config(CONFIG_DIR / "jacobian_transpose.yaml") == JTConfig()
    assert load_controller_config(CONFIG_DIR / "spline_pd.yaml") == SplinePDConfig()
    assert OSCConfig().kp == SEED_KP and OSCConfig().kv == SEED_KV
    assert JTConfig().kp == SEED_KP and JTConfig().kv == SEED_KV
    kinds = {name: type(make_controller(name)) for name in CONTROLLER_NAMES}
    assert kinds == {
        "osc": OperationalSpaceController,
        "osc_friction": OperationalSpaceController,
        "osc_observer": ObserverOSC,
        "jacobian_transpose": JacobianTransposeController,
        "spline_pd": JointSplineController,
    }
    assert make_controller("osc_friction").config.friction_compensation is True


def test_make_controller_from_another_directory(tmp_path: Path):
    (tmp_path / "osc.yaml").write_text("type: osc\nkp: [100, 100, 10]\n")
    assert make_controller("osc", config_dir=tmp_path).config == OSCConfig(kp=(100.0, 100.0, 10.0))
    with pytest.raises(ValueError, match=re.escape("controller config file")):
        make_controller("spline_pd", config_dir=tmp_path)
    with pytest.raises(
        ValueError,
        match=re.escape(
            "unknown controller 'pid'; valid: osc, osc_friction, osc_observer, jacobian_transpose, spline_pd"
        ),
    ):
        make_controller("pid")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("mapping", "message"),
    [
        (
            {"type": "osc", "kpp": [1, 2, 3]},
            "controller config: unknown key 'kpp' for type 'osc'; valid keys: ['friction_compensation', "
            "'friction_smoothing', 'kp', 'kv', 'singularity_damping', 'type']",
        ),
        (
            {"type": "pid"},
            "controller config: 'type' must be one of ['jacobian_transpose', 'osc', 'osc_observer', 'spline_pd'], "
            "got 'pid'",
        ),
        (
            {"type": "osc", "kp": [1, 2]},
            "controller config: kp must be a list of 3 finite numbers >= 0 [1/s^2], got 2 values: [1, 2]",
        ),
        (
            {"type": "jacobian_transpose", "kv": [1, -2, 3]},
            "controller config: kv must be a list of 3 finite numbers >= 0 [N s/m, N s/m, Nm s/rad]; "
            "negative gain -2 in [1, -2, 3]",
        ),
        (
            {"type": "spline_pd", "kp": [1, float("inf"), 3]},
            "controller config: kp must be a list of 3 finite numbers >= 0 [Nm/rad], got [1, inf, 3]",
        ),
        (
            {"type": "osc", "kp": "2500"},
            "controller config: kp must be a list of 3 finite numbers >= 0 [1/s^2], got '2500'",
        ),
        (
            {"type": "osc", "friction_compensation": 1},
            "controller config: friction_compensation must be true or false, got 1",
        ),
        (
            {"type": "osc", "singularity_damping": 0},
            "controller config: singularity_damping must be a finite number > 0 [1/kg], got 0",
        ),
        (
            {"type": "spline_pd", "elbow": "left"},
            "controller config: elbow must be 'down' or 'up', got 'left'",
        ),
    ],
)
def test_config_errors_are_exact(mapping, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        load_controller_config(mapping)


def test_config_file_errors(tmp_path: Path):
    path = tmp_path / "bad.yaml"
    path.write_text("type: spline_pd\nknot_spacing: -0.1\n")
    with pytest.raises(
        ValueError, match=f"^{re.escape(f'{path}: knot_spacing must be a finite number > 0 [s], got -0.1')}$"
    ):
        load_controller_config(path)
    path.write_text("- 1\n- 2\n")
    with pytest.raises(ValueError, match=re.escape("must be a mapping with a 'type' key, got [1, 2]")):
        load_controller_config(path)
