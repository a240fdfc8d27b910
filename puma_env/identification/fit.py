"""What a log determines about the arm: least-squares fits of its geometry, its joint law and its
joints' inertia and friction, and what it leaves to the nominal model.

* Geometry: the logged tip x, y are linear in the PUMA's planar lengths (a2, a3, d4, l3) at the
  logged q (``kinematics.forward_puma``), so one linear least-squares problem over every row.
* The log's law: tau = kp (q_d - q) - kv dq + G(q) per joint, kp and kv by least squares over the
  unsaturated rows of the move, G of the fitted geometry (the replay runs it).
* Joints (equation error, the course simulator's in ``benchmarks/pumasim``): with the acceleration
  the forward difference of the logged dq, every moving row of the first ``fit_duration`` s after
  the step gives, per joint j, tau_j - [M ddq]_j - C_j dq - G_j = b_j dq_j + f_j sign(dq_j)
  (+ I_j ddq_j), M, C, G of the fitted geometry with the prm's links and motor inertias: viscous b,
  Coulomb f and an extra inertia I by linear least squares. The motor inertia's placement (on the
  links or as joint armature, ``MotorInertia``) is the one whose fit leaves the smaller residual;
  an extra inertia is kept only where it exceeds three standard errors.
* Held back: the replay of the log's law on the identified plant after the fit window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from puma_env.identification.log import LogError, StepLog
from puma_env.identification.replay import REPLAY_DURATION, RISE_DURATION, Law, Replay, bias_torque, replay
from puma_env.puma560 import PUMA560, PUMASIM_JOINTS, JointModel, MotorInertia, PumaGeometry
from puma_env.robot_model import compile_model

FRICTIONLESS = JointModel(
    motor_inertia=PUMASIM_JOINTS.motor_inertia,  # puma560.prm's Imotor (puma_env.provenance)
    placement=MotorInertia.LINK,
    viscous=(0.0, 0.0, 0.0),
    coulomb=(0.0, 0.0, 0.0),
)
MIN_MOVING_ROWS = 20  # per joint in the fit window
MAX_CONDITION = 1e6  # of a least-squares regressor (columns scaled to unit norm)
SIGNIFICANT = 3.0  # standard errors an extra inertia must exceed to be kept


def _condition(a: np.ndarray) -> float:
    norms = np.linalg.norm(a, axis=0)
    if np.any(norms == 0):
        return np.inf
    return float(np.linalg.cond(a / norms))


def _least_squares(a: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients, their standard errors (from the residual variance) and the residuals."""
    coef, *_ = np.linalg.lstsq(a, y, rcond=None)
    r = y - a @ coef
    dof = max(len(y) - a.shape[1], 1)
    cov = np.linalg.inv(a.T @ a) * float(r @ r) / dof
    return coef, np.sqrt(np.diag(cov)), r


@dataclass(frozen=True)
class GeometryFit:
    geometry: PumaGeometry
    stderr: np.ndarray  # (4,) m
    rms: float  # m, x and y residuals over every row
    worst: float  # m


def geometry_basis(q: np.ndarray) -> np.ndarray:
    """The (2n, 4) regressor of x then y in (a2, a3, d4, l3) at the rows q (the module doc)."""
    q1 = q[:, 0]
    q12, q123 = q1 + q[:, 1], q.sum(axis=1)
    return np.concatenate(
        [
            np.column_stack([np.cos(q1), np.cos(q12), np.sin(q12), np.sin(q123)]),
            np.column_stack([-np.sin(q1), -np.sin(q12), np.cos(q12), np.cos(q123)]),
        ]
    )


def fit_geometry(log: StepLog) -> GeometryFit:
    """The PUMA lengths that put the logged q's tip on the logged x, y (least squares, every row)."""
    basis = geometry_basis(log.q)
    condition = _condition(basis)
    if condition > MAX_CONDITION:
        raise LogError(
            f"too little excitation: the tip columns cannot tell the link lengths apart (regressor condition "
            f"{condition:.3g} > {MAX_CONDITION:.0g}); the log's joints must move"
        )
    coef, stderr, r = _least_squares(basis, np.concatenate([log.pose[:, 0], log.pose[:, 1]]))
    geometry = PumaGeometry(*(float(v) for v in coef))
    if geometry.a2 <= 0 or geometry.d4 <= 0 or geometry.l3 < 0:
        raise LogError(f"the tip columns give no PUMA geometry (a2, d4 > 0, l3 >= 0): fitted {geometry}")
    return GeometryFit(geometry, stderr, float(np.sqrt(np.mean(r**2))), float(np.max(np.abs(r))))


def move_rows(log: StepLog, duration: float) -> np.ndarray:
    """The rows of the first ``duration`` seconds after the step (the step row included), within the log."""
    k = log.step_index
    if k == 0:
        raise LogError("too little excitation: the set point q_d never changes, so the log holds no move to fit")
    return np.arange(k, min(k + round(duration / log.control_period), len(log.time) - 1))


@dataclass(frozen=True)
class LawFit:
    kp: np.ndarray  # (3,) Nm/rad
    kv: np.ndarray  # (3,) Nm s/rad
    rms: np.ndarray  # (3,) Nm


def fit_law(log: StepLog, plant: mujoco.MjModel, duration: float = REPLAY_DURATION) -> LawFit:
    """kp, kv per joint of tau = kp (q_d - q) - kv dq + G(q) over the unsaturated rows of the move."""
    rows = move_rows(log, duration)
    data = mujoco.MjData(plant)
    gravity = np.array([bias_torque(plant, data, log.q[i], None) for i in rows])
    limits = plant.actuator_ctrlrange[:, 1]
    kp, kv, rms = np.zeros(3), np.zeros(3), np.zeros(3)
    for j in range(3):
        ok = np.abs(log.torque[rows, j]) < limits[j] - 1e-3
        a = np.column_stack([(log.q_desired - log.q)[rows, j], -log.dq[rows, j]])[ok]
        if ok.sum() < MIN_MOVING_ROWS or _condition(a) > MAX_CONDITION:
            raise LogError(
                f"too little excitation: joint {j + 1}'s torque is below its limit ({limits[j]:g} Nm) in "
                f"{int(ok.sum())} of the {rows.size} rows of the move, too few or too alike to fit the log's law "
                f"(at least {MIN_MOVING_ROWS} rows)"
            )
        (kp[j], kv[j]), _, r = _least_squares(a, (log.torque[rows, j] - gravity[:, j])[ok])
        rms[j] = np.sqrt(np.mean(r**2))
    return LawFit(kp, kv, rms)


def equation_error(
    log: StepLog, rows: np.ndarray, joints: JointModel = FRICTIONLESS, geometry: PumaGeometry = PUMA560
) -> np.ndarray:
    """tau - M ddq - C dq - G per row of ``rows`` on the plant of ``geometry`` and ``joints``
    (friction-free), shape (n, 3)."""
    model = compile_model(geometry, replace(joints, viscous=(0.0,) * 3, coulomb=(0.0,) * 3))
    data = mujoco.MjData(model)
    ddq = (log.dq[rows + 1] - log.dq[rows]) / log.control_period
    mass = np.zeros((3, 3))
    out = np.empty((rows.size, 3))
    for n, i in enumerate(rows):
        data.qpos[:], data.qvel[:] = log.q[i], log.dq[i]
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, mass)
        out[n] = log.torque[i] - data.qfrc_bias - mass @ ddq[n]
    return out


def fit_joints(
    log: StepLog,
    duration: float = RISE_DURATION,
    extra_joints: tuple[int, ...] = (0,),
    geometry: PumaGeometry = PUMA560,
    placement: MotorInertia = MotorInertia.LINK,
) -> tuple[JointModel, dict[str, np.ndarray]]:
    """Viscous, Coulomb (and extra inertia on ``extra_joints``) per joint by linear least squares on
    the first ``duration`` s; also returns each joint's residual RMS [Nm] and the coefficients'
    standard errors. ``LogError`` when a joint moves too little to fit."""
    rows = move_rows(log, duration)
    base = replace(FRICTIONLESS, placement=placement)
    residual = equation_error(log, rows, base, geometry)
    ddq = (log.dq[rows + 1] - log.dq[rows]) / log.control_period
    viscous, coulomb, extra = np.zeros(3), np.zeros(3), np.zeros(3)
    rms, stderr = np.zeros(3), []
    for j in range(3):
        dq = log.dq[rows, j]
        moving = dq != 0.0
        columns = [dq, np.sign(dq)] + ([ddq[:, j]] if j in extra_joints else [])
        a = np.column_stack(columns)[moving]
        if moving.sum() < MIN_MOVING_ROWS or _condition(a) > MAX_CONDITION:
            raise LogError(
                f"too little excitation: joint {j + 1} moves in {int(moving.sum())} rows of the {duration:g} s "
                f"after the step (t = {log.time[log.step_index]:.4f} s), too few or too alike to fit its friction "
                f"(at least {MIN_MOVING_ROWS} rows of varied speed)"
            )
        coef, se, r = _least_squares(a, residual[moving, j])
        viscous[j], coulomb[j] = coef[0], coef[1]
        if j in extra_joints:
            extra[j] = coef[2]
        rms[j] = np.sqrt(np.mean(r**2))
        stderr.append(se)
    joints = replace(
        base,
        viscous=tuple(float(v) for v in viscous),
        coulomb=tuple(float(v) for v in coulomb),
        extra_inertia=tuple(float(v) for v in extra),
    )
    return joints, {"rms": rms, "stderr": np.array(stderr, dtype=object)}


@dataclass(frozen=True)
class Identified:
    """What ``identify`` found in a log, and how well it replays."""

    geometry: GeometryFit
    joints: JointModel
    joint_stats: dict[str, np.ndarray]
    extra_joints: tuple[int, ...]  # the joints whose extra inertia the log determines
    placement_rms: dict[MotorInertia, float]  # mean residual RMS of each placement's fit [Nm]
    law: LawFit
    replay: Replay
    fit_duration: float

    @property
    def model(self) -> mujoco.MjModel:
        return compile_model(self.geometry.geometry, self.joints)


def check_windows(log: StepLog, fit_duration: float, replay_duration: float) -> None:
    """``LogError`` unless 0 < ``fit_duration`` < ``replay_duration`` (finite) and the log goes on
    past the fit window after its step, so that some of the replay is held back."""
    if not (math.isfinite(replay_duration) and 0 < fit_duration < replay_duration):
        raise LogError(f"need finite 0 < fit duration < replay duration, got {fit_duration:g} s, {replay_duration:g} s")
    move_rows(log, fit_duration)  # refuses a log without a step
    step = float(log.time[log.step_index])
    after = float(log.time[-1]) - step
    if after <= fit_duration:
        raise LogError(
            f"the log ends {after:.3g} s after the step (t = {step:.4f} s), within the "
            f"{fit_duration:g} s fit window: nothing is left to hold back (a log must go on past the fit window)"
        )


def identify(log: StepLog, fit_duration: float = RISE_DURATION, replay_duration: float = REPLAY_DURATION) -> Identified:
    """Geometry, the joints' friction and extra inertia and the motor inertia's placement from
    ``log`` (the module doc), the log's law, and the replay of that law on the identified plant.
    ``LogError`` (one line) for a log it cannot use, also when its values overflow the fits."""
    check_windows(log, fit_duration, replay_duration)
    try:
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            return _identify(log, fit_duration, replay_duration)
    except (FloatingPointError, np.linalg.LinAlgError) as error:
        raise LogError(f"the fits fail on this log ({error}): its values are not a step response to fit") from None


def _identify(log: StepLog, fit_duration: float, replay_duration: float) -> Identified:
    geometry = fit_geometry(log)
    g = geometry.geometry
    everywhere = {p: fit_joints(log, fit_duration, (0, 1, 2), g, p) for p in MotorInertia}
    placement_rms = {p: float(np.mean(stats["rms"])) for p, (_, stats) in everywhere.items()}
    placement = min(placement_rms, key=placement_rms.__getitem__)
    joints, stats = everywhere[placement]
    se = [stats["stderr"][j][2] for j in range(3)]
    extra = tuple(j for j in range(3) if joints.extra_inertia[j] > SIGNIFICANT * se[j])
    if extra != (0, 1, 2):
        joints, stats = fit_joints(log, fit_duration, extra, g, placement)
    model = compile_model(g, joints)
    law = fit_law(log, model, replay_duration)
    result = replay(model, Law(model, kp=law.kp, kv=law.kv), log, replay_duration, fit_duration=fit_duration)
    return Identified(geometry, joints, stats, extra, placement_rms, law, result, fit_duration)
