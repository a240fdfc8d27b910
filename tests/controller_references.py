"""References for the controller tests, computed here from MuJoCo: M, the bias forces, the tip's
pose and Jacobian, J-dot by finite differences, the OSC law in plain NumPy, and a closed loop on
the plant with no env."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from puma_env import kinematics
from puma_env.model import load_model

SEED_KP = (2500.0, 1500.0, 400.0)  # the seed's Table 3
SEED_KV = (20.0, 100.0, 40.0)
FRAME_SKIP = 10  # 1 ms physics, 100 Hz control, torque held for 10 ms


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


def reaching_the_angle_itself(pose: np.ndarray) -> np.ndarray:
    """Joint angles reaching ``pose`` whose summed tool angle is ``pose``'s itself, not a turn away
    (``inverse`` may return either): an error against a target near +pi then needs the wrap."""
    q = kinematics.inverse(pose)
    q[2] -= 2.0 * math.pi * round((kinematics.forward(q)[2] - pose[2]) / (2.0 * math.pi))
    np.testing.assert_allclose(kinematics.forward(q), pose, atol=1e-12)
    return q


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
