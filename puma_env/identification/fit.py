"""What a log determines about the arm: least-squares fits of its geometry, its joint law and its
joints' inertia and friction, and what it leaves to the nominal model.

* Geometry: the logged tip x, y are linear in the PUMA's planar lengths (a2, a3, d4, l3) at the
  logged q (``kinematics.forward_puma``), so one linear least-squares problem over every row.
* The log's law: tau = kp (q_d - q) - kv dq + G(q) per joint, kp and kv by least squares over the
  unsaturated rows of the move, G of the fitted geometry (the replay runs it). A residual far above
  the log's printing (``GRAVITY_RESIDUAL``) says the log's G is not the prm links'.
* Joints (equation error, the course simulator's in ``benchmarks/pumasim``): with the acceleration
  the forward difference of the logged dq, every row of the first ``fit_duration`` s after the step
  where joint j moves (|dq_j| >= ``MOVING_SPEED``; slower, it sticks or creeps and its friction is
  anywhere below the Coulomb level) gives
  tau_j - [M ddq]_j - C_j dq - G_j = b_j dq_j + f_j sign(dq_j) + sum_{i >= j} I_i (ddq_1 + ... + ddq_i),
  M, C, G of the fitted geometry with the prm's links and motor inertias. I_i is an extra inertia on
  link i's body, as the model file puts it (``puma560.set_joints``): the axes are parallel, so link i
  turns at dq_1 + ... + dq_i and its inertia adds I_i to M_jk for every j, k <= i. The three joints'
  equations make one linear least-squares problem in viscous b, Coulomb f and I, all >= 0 (a joint
  whose fit wants less than 0 gets 0, at its bound). The standard errors allow for the residuals'
  correlation in time (``lsq.hac_stderr``; the shipped log's stay correlated for 15 rows), which
  the textbook ones, from the residual variance alone, take as independent. The motor inertia's
  placement (on the links or as joint armature, ``MotorInertia``) is the one whose fit leaves the
  smaller residual; an extra inertia is kept only where it exceeds three standard errors.
* Held back: the replay of the log's law on the identified plant after the fit window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from puma_env.identification.log import LogError, StepLog
from puma_env.identification.lsq import hac_stderr, nonnegative_least_squares, residual_correlation_lags
from puma_env.identification.replay import (
    REPLAY_DURATION,
    RISE_DURATION,
    Law,
    Replay,
    bias_torque,
    replay,
    window_rows,
)
from puma_env.kinematics import puma_tip_regressor
from puma_env.puma560 import PUMA560, PUMASIM_JOINTS, JointModel, MotorInertia, PumaGeometry
from puma_env.robot_model import compile_model

FRICTIONLESS = JointModel(
    motor_inertia=PUMASIM_JOINTS.motor_inertia,  # puma560.prm's Imotor (puma_env.provenance)
    placement=MotorInertia.LINK,
    viscous=(0.0, 0.0, 0.0),
    coulomb=(0.0, 0.0, 0.0),
)
MIN_MOVING_ROWS = 20  # per joint in the fit window
# rad/s: slower, a joint sticks or creeps. A stuck joint of MuJoCo's soft friction creeps at up to
# 3.4e-4 rad/s; the shipped log's slowest moving row (joint 1 breaking away) is at 8.2e-4 rad/s
# (tests/test_identify*.py measure both).
MOVING_SPEED = 5e-4
# rad, per joint in the fit window. Less, and the fit is off by more than its errors say: joint 3
# dragged 4.7e-3 rad by the others, or joint 1 moving 3.8e-3 rad on a 0.02 rad step, fit viscous
# friction of 3.7 and 26 Nm s/rad for 0.7 and 15 (tests/test_identify_synthetic.py refuses both).
MIN_TRAVEL = 0.01
GRAVITY_RESIDUAL = 0.01  # Nm: the law's residual above which the log's G is not the prm links'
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
    """The (2n, 4) regressor of x then y in (a2, a3, d4, l3) at the rows q (``kinematics.puma_tip_regressor``)."""
    regressor = puma_tip_regressor(q)
    return np.concatenate([regressor[:, 0], regressor[:, 1]])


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
    return np.arange(k, min(k + window_rows(duration, log.control_period), len(log.time) - 1))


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
        # A PD law pulls towards q_d and damps. A P law's kv fits to about 0, either side: a negative
        # damping time kv / kp shorter than one control period is within what the rows tell.
        if kp[j] <= 0 or kv[j] < -kp[j] * log.control_period:
            raise LogError(
                f"joint {j + 1}'s torque fits the log's law with kp {kp[j]:.4g} Nm/rad and kv {kv[j]:.4g} Nm s/rad, "
                "where a PD law has kp > 0 and kv >= 0 (a torque of the wrong sign, or not the commanded torque?)"
            )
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


def joint_regressor(dq: np.ndarray, ddq: np.ndarray, j: int, extra_joints: tuple[int, ...]) -> np.ndarray:
    """Joint j's regressor at rows of (dq, ddq) (n, 3): b_j (dq_j), f_j (sign dq_j), then one column
    per link i of ``extra_joints``: where i >= j, link i's angular acceleration ddq_1 + ... + ddq_i
    (the axes are parallel; its extra inertia acts on joint j), else 0. Laid out as
    [b_1, f_1, b_2, f_2, b_3, f_3, I_i ...]."""
    a = np.zeros((dq.shape[0], 6 + len(extra_joints)))
    a[:, 2 * j] = dq[:, j]
    a[:, 2 * j + 1] = np.sign(dq[:, j])
    link_acceleration = np.cumsum(ddq, axis=1)
    for column, i in enumerate(extra_joints):
        if i >= j:
            a[:, 6 + column] = link_acceleration[:, i]
    return a


def _joint_columns(j: int, extra_joints: tuple[int, ...]) -> list[int]:
    """Joint j's own columns of ``joint_regressor``'s layout: its viscous, its Coulomb and, where
    link j has one, its link's extra inertia."""
    return [2 * j, 2 * j + 1, *(6 + column for column, i in enumerate(extra_joints) if i == j)]


def window_motion(log: StepLog) -> tuple[np.ndarray, np.ndarray]:
    """Per joint, how much it moves in each fit window the log holds: row i of each (n, 3) array is
    the window of the first i + 1 rows from the step (``move_rows``), its rows at |dq| >=
    ``MOVING_SPEED`` and its travel [rad], the range of q over those rows and the one after (whose q
    the last row's dq reaches)."""
    k = log.step_index
    after = log.q[k:]
    moving = np.cumsum(np.abs(log.dq[k:-1]) >= MOVING_SPEED, axis=0)
    travel = (np.maximum.accumulate(after) - np.minimum.accumulate(after))[1:]
    return moving, travel


def moves_enough(moving: np.ndarray, travel: np.ndarray) -> np.ndarray:
    """Where a joint moves enough to fit: ``MIN_MOVING_ROWS`` moving rows and ``MIN_TRAVEL``."""
    return (moving >= MIN_MOVING_ROWS) & (travel >= MIN_TRAVEL)


def _check_moving(log: StepLog, rows: np.ndarray) -> None:
    """``LogError`` for the first joint that does not move enough in ``rows`` (``moves_enough``; one
    line within 100 columns)."""
    moving, travel = np.zeros(3), np.zeros(3)
    if rows.size:
        moving, travel = (window[rows.size - 1] for window in window_motion(log))
    short = np.flatnonzero(~moves_enough(moving, travel))
    if short.size:
        j = int(short[0])
        raise LogError(
            f"joint {j + 1} moves too little: {travel[j]:.2g} rad, {int(moving[j])} moving rows; "
            f"needs {MIN_TRAVEL:g} rad, {MIN_MOVING_ROWS} rows"
        )


def fit_joints(
    log: StepLog,
    duration: float = RISE_DURATION,
    extra_joints: tuple[int, ...] = (0,),
    geometry: PumaGeometry = PUMA560,
    placement: MotorInertia = MotorInertia.LINK,
) -> tuple[JointModel, dict[str, np.ndarray]]:
    """Viscous, Coulomb per joint and an extra inertia on each link of ``extra_joints``, all >= 0,
    by one least-squares fit of the three joints' equations on the moving rows of the first
    ``duration`` s (the module doc). Also returns each joint's residual RMS [Nm] ("rms"), the
    coefficients' standard errors ("stderr": per joint viscous, Coulomb and, on ``extra_joints``,
    its link's extra inertia; NaN at a bound), which of them sit at their bound 0 ("at_bound", same
    layout) and the lags of the errors' correlation ("lags"). ``LogError`` when a joint moves too
    little to fit."""
    rows = move_rows(log, duration)
    base = replace(FRICTIONLESS, placement=placement)
    residual = equation_error(log, rows, base, geometry)
    ddq = (log.dq[rows + 1] - log.dq[rows]) / log.control_period
    blocks, targets, times = [], [], []
    _check_moving(log, rows)
    for j in range(3):
        moving = np.abs(log.dq[rows, j]) >= MOVING_SPEED
        a = joint_regressor(log.dq[rows], ddq, j, extra_joints)[moving]
        own = a[:, _joint_columns(j, extra_joints)]
        if _condition(own) > MAX_CONDITION:
            raise LogError(
                f"too little excitation: joint {j + 1}'s speeds in the {duration:g} s after the step are too "
                f"alike to tell its viscous from its Coulomb friction (regressor condition {_condition(own):.3g})"
            )
        blocks.append(a)
        targets.append(residual[moving, j])
        times.append(rows[moving])
    a, y, time = np.vstack(blocks), np.concatenate(targets), np.concatenate(times)
    if _condition(a) > MAX_CONDITION:
        raise LogError(
            f"too little excitation: the links' accelerations in the {duration:g} s after the step are too alike "
            f"to tell their extra inertias apart (regressor condition {_condition(a):.3g})"
        )
    coef = nonnegative_least_squares(a, y)
    r = y - a @ coef
    joint_of = np.concatenate([np.full(len(t), j) for j, t in enumerate(targets)])
    lags = residual_correlation_lags([r[joint_of == j] for j in range(3)], cap=rows.size // 4)
    free = coef > 0.0
    se = np.full(coef.size, np.nan)
    if free.any():
        se[free] = hac_stderr(a[:, free], r, time, lags)
    extra = np.zeros(3)
    extra[list(extra_joints)] = coef[6:]
    stderr, at_bound = [], []
    for j in range(3):
        index = _joint_columns(j, extra_joints)
        stderr.append(se[index])
        at_bound.append(~free[index])
    joints = replace(
        base,
        viscous=tuple(float(v) for v in coef[0:6:2]),
        coulomb=tuple(float(v) for v in coef[1:6:2]),
        extra_inertia=tuple(float(v) for v in extra),
    )
    rms = np.array([np.sqrt(np.mean(r[joint_of == j] ** 2)) for j in range(3)])
    stats = {
        "rms": rms,
        "stderr": np.array(stderr, dtype=object),
        "at_bound": np.array(at_bound, dtype=object),
        "lags": np.array(lags),
    }
    return joints, stats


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

    @property
    def gravity_differs(self) -> bool:
        """The log's law leaves more than ``GRAVITY_RESIDUAL`` on some joint with G of the prm links
        at the fitted geometry: the log's gravity is another, and the friction fit (its Coulomb
        level, a constant torque while a joint moves one way) takes up the difference."""
        return bool(np.max(self.law.rms) > GRAVITY_RESIDUAL)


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
    se = [stats["stderr"][j][2] for j in range(3)]  # NaN at the bound 0: not kept
    extra = tuple(j for j in range(3) if joints.extra_inertia[j] > SIGNIFICANT * se[j])
    if extra != (0, 1, 2):
        joints, stats = fit_joints(log, fit_duration, extra, g, placement)
    model = compile_model(g, joints)
    law = fit_law(log, model, replay_duration)
    result = replay(model, Law(model, kp=law.kp, kv=law.kv), log, replay_duration, fit_duration=fit_duration)
    return Identified(geometry, joints, stats, extra, placement_rms, law, result, fit_duration)
