"""``puma-identify`` on synthetic logs: a step response of a known plant, simulated here in MuJoCo and
written in the course simulator's format, must give back the plant it came from."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from scipy.optimize import nnls

from puma_env.identification.fit import (
    FRICTIONLESS,
    MOVING_SPEED,
    geometry_basis,
    identify,
    joint_regressor,
    move_rows,
)
from puma_env.identification.log import read_step_log
from puma_env.identification.lsq import hac_stderr, nonnegative_least_squares
from puma_env.kinematics import forward_puma, jacobian_puma
from puma_env.puma560 import PUMA560, PUMASIM_JOINTS, JointModel, MotorInertia, PumaGeometry
from puma_env.robot_model import compile_model
from train.identify import main

PERIOD = 0.0020142  # s, the shipped log's
GEOMETRY = PumaGeometry(a2=0.44, a3=-0.03, d4=0.42, l3=0.15)  # not the prm's: the fit must find it
JOINTS = JointModel(
    motor_inertia=PUMASIM_JOINTS.motor_inertia,
    placement=MotorInertia.LINK,
    viscous=(15.0, 8.0, 0.7),
    coulomb=(6.0, 1.5, 0.3),
    extra_inertia=(0.4, 0.1, 0.05),  # on every link: links 2 and 3's act on joint 1 too
)


def write_step_log(
    path: Path,
    joints: JointModel = JOINTS,
    step: float | tuple[float, float, float] = 0.1745,
    gravity: float = 9.81,
    seconds: float = 1.0,
) -> Path:
    """The course simulator's experiment on the plant of ``GEOMETRY`` and ``joints``: at rest for
    0.1 s, then the set point steps by ``step`` on every joint under tau = 400 (q_d - q) - 40 dq + G(q),
    each torque held for one period of two physics steps; ``gravity`` [m/s^2] for the plant and its G."""
    plant = compile_model(GEOMETRY, joints)
    plant.opt.timestep = PERIOD / 2
    plant.opt.gravity[2] = -gravity
    bias = plant.__copy__()
    bias.dof_damping[:], bias.dof_frictionloss[:] = 0.0, 0.0
    data, bias_data = mujoco.MjData(plant), mujoco.MjData(bias)
    limits = plant.actuator_ctrlrange[:, 1]
    rest = round(0.1 / PERIOD)
    lines = []
    for i in range(round(seconds / PERIOD)):
        q, dq = data.qpos.copy(), data.qvel.copy()
        q_desired = np.asarray(step, dtype=float) * np.ones(3) if i >= rest else np.zeros(3)
        bias_data.qpos[:] = q
        mujoco.mj_forward(bias, bias_data)
        tau = np.clip(400.0 * (q_desired - q) - 40.0 * dq + bias_data.qfrc_bias, -limits, limits)
        pose, rate = forward_puma(q, GEOMETRY), jacobian_puma(q, GEOMETRY) @ dq
        row = [100.0 + i * PERIOD, *q, *dq, *q_desired, *tau, *pose, *rate, 0.0, 0.0, 0.0]
        lines.append("\t".join(f"{v:.6f}" for v in row))
        data.ctrl[:] = tau
        mujoco.mj_step(plant, data, nstep=2)
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_geometry_regressor_is_forward_puma_of_the_geometry():
    """fit_geometry's (2n, 4) regressor times (a2, a3, d4, l3) is the tip's x then y of ``forward_puma``."""
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, (40, 3))
    for geometry in (PUMA560, GEOMETRY):
        tip = forward_puma(q, geometry)
        np.testing.assert_allclose(geometry_basis(q) @ geometry, np.concatenate([tip[:, 0], tip[:, 1]]), atol=1e-15)


def test_the_extra_inertia_columns_are_what_the_model_file_adds():
    """The fit's extra-inertia columns times I give (M(I) - M(0)) ddq for MuJoCo's M of the model
    file (``compile_model``, which puts I on the links' bodies): I_i acts on every joint j <= i."""
    base = replace(FRICTIONLESS, extra_inertia=(0.0, 0.0, 0.0))
    extra = (0.4, 0.1, 0.05)
    ddq = np.random.default_rng(0).normal(size=(5, 3))
    for placement in MotorInertia:
        for q in ([0.0, 0.0, 0.0], [0.3, -1.1, 0.7]):
            masses = []
            for joints in (base, replace(base, extra_inertia=extra)):
                model = compile_model(GEOMETRY, replace(joints, placement=placement))
                data, mass = mujoco.MjData(model), np.zeros((3, 3))
                data.qpos[:] = q
                mujoco.mj_forward(model, data)
                mujoco.mj_fullM(model, data, mass)
                masses.append(mass)
            torque = ddq @ (masses[1] - masses[0]).T
            for j in range(3):
                columns = joint_regressor(np.ones_like(ddq), ddq, j, (0, 1, 2))[:, 6:]
                np.testing.assert_allclose(columns @ extra, torque[:, j], atol=1e-12)


def test_a_synthetic_log_gives_back_its_plant(tmp_path):
    result = identify(read_step_log(write_step_log(tmp_path / "step.tsv")))
    np.testing.assert_allclose(result.geometry.geometry, GEOMETRY, atol=1e-5)
    j = result.joints
    assert j.placement is MotorInertia.LINK and result.extra_joints == (0, 1, 2)
    # MuJoCo's implicit damping acts on a later velocity than the logged one the fit uses (the
    # course simulator's integrator is not known, so the fit is not tuned to MuJoCo's): on this plant
    # without extra inertia the fit finds 0.039 / 0.010 / 0.001 kg m^2 of it and moves the friction
    # by up to 3 % (viscous) and 5 % (Coulomb). Within these tolerances the fit has the plant.
    np.testing.assert_allclose(j.viscous, JOINTS.viscous, rtol=0.05)
    np.testing.assert_allclose(j.coulomb, JOINTS.coulomb, rtol=0.06)
    np.testing.assert_allclose(j.extra_inertia, JOINTS.extra_inertia, atol=0.05)
    windows = result.replay.windows()
    assert np.all(result.replay.rms(windows["settling (held back)"]) < 1e-3)  # rad
    assert not result.gravity_differs


@pytest.mark.parametrize(
    ("viscous", "coulomb", "joint", "friction"),
    [
        ((15.0, 8.0, 0.0), (6.0, 1.5, 0.0), 3, "viscous 0 (at bound) Nm s/rad, Coulomb 0 (at bound) Nm"),
        ((15.0, 8.0, 0.7), (0.0, 1.5, 0.3), 1, "viscous 15.0"),  # then its ± and "Coulomb 0 (at bound) Nm"
    ],
)
def test_friction_at_its_bound_is_printed_with_the_footnote_and_written_as_zero(
    viscous, coulomb, joint, friction, tmp_path, capsys
):
    """A coefficient at its bound is printed as such, with the footnote, a Coulomb one alone too."""
    joints = replace(JOINTS, viscous=viscous, coulomb=coulomb)
    out = tmp_path / "model.yaml"
    assert main([str(write_step_log(tmp_path / "step.tsv", joints)), "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    (printed,) = [line for line in lines if line.startswith(f"  joint {joint}: ")]
    assert printed.startswith(f"  joint {joint}: {friction}") and printed.endswith(", Coulomb 0 (at bound) Nm")
    assert lines.count("  (at bound: the fit wants less than 0, the model has 0)") == 1, lines
    fitted = yaml.safe_load(out.read_text())["joints"]
    for name, plant in (("viscous", viscous), ("coulomb", coulomb)):
        assert [v == 0.0 for v in fitted[name]] == [v == 0.0 for v in plant], fitted
    nonzero = [k for k in range(3) if coulomb[k] > 0]
    np.testing.assert_allclose(np.array(fitted["coulomb"])[nonzero], np.array(coulomb)[nonzero], rtol=0.05)


@pytest.mark.parametrize(("step", "joint", "rows"), [(1e-3, 1, 0), (3e-3, 1, 0)])
def test_a_barely_moving_log_is_refused_in_one_line(step, joint, rows, tmp_path, capsys):
    """Torques below the Coulomb level: MuJoCo's soft friction lets the stuck joints creep, slower
    than ``MOVING_SPEED`` (joint 2 of the 1e-3 rad step at 3.4e-4 rad/s, the fastest)."""
    out, path = tmp_path / "model.yaml", write_step_log(tmp_path / "step.tsv", step=step)
    log = read_step_log(path)
    creep = np.abs(log.dq[move_rows(log, 0.25), :2]).max()
    # Joint 2 of the 3e-3 rad step creeps faster: its travel, 2.4e-4 rad, would refuse it.
    assert creep < MOVING_SPEED if step == 1e-3 else creep > MOVING_SPEED
    assert main([str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"error: joint {joint} moves too little: " in err, err
    assert f" rad, {rows} moving rows; needs 0.01 rad, 20 rows" in err, err
    assert len(err.rstrip("\n")) <= 100
    assert not out.exists()


def test_a_log_barely_travelling_is_refused(tmp_path, capsys):
    """A 5e-4 rad step on joints 1 and 2 without Coulomb friction: joint 1 moves, in 100 rows, but
    by 3.4e-4 rad, too little to fit."""
    joints = replace(JOINTS, viscous=(15.0, 8.0, 0.7), coulomb=(0.0, 0.0, 0.3))
    out = tmp_path / "model.yaml"
    assert main([str(write_step_log(tmp_path / "step.tsv", joints, step=5e-4)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert (
        err.count("\n") == 1
        and "joint 1 moves too little: 0.00034 rad, 100 moving rows; needs 0.01 rad, 20 rows\n" in err
    )
    assert not out.exists()


@pytest.mark.parametrize(
    ("step", "message"),
    [
        ((0.1745, 0.1745, 0.0), "joint 3 moves too little: 0.0047 rad, 123 moving rows"),  # dragged by the others
        (0.02, "joint 1 moves too little: 0.0038 rad, 110 moving rows"),  # its PD torque barely above Coulomb
    ],
)
def test_a_joint_travelling_under_0_01_rad_is_refused(step, message, tmp_path, capsys):
    out = tmp_path / "model.yaml"
    assert main([str(write_step_log(tmp_path / "step.tsv", step=step)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{message}; needs 0.01 rad, 20 rows" in err, err
    assert not out.exists()


def test_another_gravity_is_warned_about(tmp_path, capsys):
    out = tmp_path / "model.yaml"
    assert main([str(write_step_log(tmp_path / "step.tsv", gravity=10.3)), "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    warnings = [line for line in lines if "warning" in line]
    assert warnings == [
        "  warning: above 0.01 Nm, the log's gravity is not the prm links': Coulomb is not determined"
    ], lines
    assert max(len(line) for line in lines) <= 100


def test_nonnegative_least_squares_and_correlated_errors():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(200, 4))
    y = a @ np.array([1.0, -0.5, 0.0, 2.0]) + 0.01 * rng.normal(size=200)
    x = nonnegative_least_squares(a, y)
    assert x[1] == 0.0 and np.all(x >= 0)
    np.testing.assert_allclose(x, nnls(a, y)[0], atol=1e-12)
    # Residuals that persist over 20 rows: the textbook error is too small, the lag-20 one is not.
    column = np.repeat(rng.normal(size=10), 20)[:, None]
    noise = np.repeat(rng.normal(size=10), 20)
    textbook = hac_stderr(column, noise, np.arange(200), lags=0)[0]
    correlated = hac_stderr(column, noise, np.arange(200), lags=20)[0]
    assert correlated > 2.5 * textbook
