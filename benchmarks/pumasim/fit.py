"""What the log determines about the simulator's joints: an equation-error least-squares fit.

With the log's q, dq and applied torque, and the acceleration as the forward difference of its dq
(the simulator's step from row i to i + 1), every row of the move gives, per joint j,

    tau_j - [M(q) ddq]_j - C_j(q, dq) dq - G_j(q)
        = b_j dq_j + f_j sign(dq_j) + sum over links i >= j of I_i (ddq_1 + ... + ddq_i)

with M, C, G of the PUMA chain with the motor inertias on their links (``MotorInertia.LINK``): one
non-negative least-squares problem over the three joints in viscous b, Coulomb f and an extra
inertia I on a link (on link 1 only: links 2 and 3 need none, ``python -m benchmarks.pumasim fit
--extra-all`` shows it), which turns with the sum of the joint speeds up to it. Rows where a joint
barely moves (below ``puma_env.identification.fit``'s moving speed: it sticks, its friction is
anywhere below the Coulomb level) are left out. The fit uses the rise (the first
``RISE_DURATION`` s after the step) only; the replay of the settling that follows is the check.
The fit itself is ``puma_env.identification.fit`` (what ``puma-identify`` runs); this module adds
the looks that one log allows beside it.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
from scipy.optimize import least_squares

from benchmarks.pumasim.log import StepLog, load_log
from benchmarks.pumasim.replay import RISE_DURATION, Law, replay
from puma_env.identification import fit as identification
from puma_env.identification.fit import FRICTIONLESS, move_rows
from puma_env.model import MODEL_XML, Plant, load_model
from puma_env.puma560 import PUMASIM_JOINTS, JointModel, pumasim_spec


def pumasim_plant(joints: JointModel) -> mujoco.MjModel:
    return pumasim_spec(str(MODEL_XML), joints).compile()


def fit_rows(log: StepLog, duration: float = RISE_DURATION) -> np.ndarray:
    """The rows of the first ``duration`` seconds of the move (the step row included)."""
    return move_rows(log, duration)


def equation_error(log: StepLog, rows: np.ndarray, joints: JointModel = FRICTIONLESS) -> np.ndarray:
    """tau - M ddq - C dq - G per row of ``rows`` on the plant of ``joints`` (friction-free), (n, 3)."""
    return identification.equation_error(log, rows, joints)


def fit_joints(
    log: StepLog | None = None, duration: float = RISE_DURATION, extra_joints: tuple[int, ...] = (0,)
) -> tuple[JointModel, dict[str, np.ndarray]]:
    """``puma_env.identification.fit.fit_joints`` on the sample log with the prm geometry and the
    motor inertias on the links."""
    return identification.fit_joints(load_log() if log is None else log, duration, extra_joints)


def free_mass_fit(log: StepLog | None = None, duration: float = 0.6) -> np.ndarray:
    """A model-free look at the inertia: per joint j, tau_j - C_j dq - G_j regressed on all three
    accelerations, dq_j and sign(dq_j) over the moving rows of the first ``duration`` s: one row of a
    constant 3 x 3 M (the arm moves by 0.19 rad at most) plus friction. Returns (3, 5): M row, viscous,
    Coulomb per joint."""
    log = load_log() if log is None else log
    rows = fit_rows(log, duration)
    no_motor = replace(FRICTIONLESS, motor_inertia=(0.0,) * 3)
    # tau - C dq - G = the equation error of the plant without any inertia beyond the rigid links',
    # plus M_rigid ddq: add it back so that the regression sees the whole M.
    rigid = pumasim_plant(no_motor)
    data = mujoco.MjData(rigid)
    ddq = (log.dq[rows + 1] - log.dq[rows]) / log.control_period
    target = np.empty((rows.size, 3))
    for n, i in enumerate(rows):
        data.qpos[:], data.qvel[:] = log.q[i], log.dq[i]
        mujoco.mj_forward(rigid, data)
        target[n] = log.torque[i] - data.qfrc_bias
    out = np.empty((3, 5))
    for j in range(3):
        dq = log.dq[rows, j]
        moving = dq != 0.0
        a = np.column_stack([ddq, dq, np.sign(dq)])[moving]
        out[j] = np.linalg.lstsq(a, target[moving, j], rcond=None)[0]
    return out


def holding_torques(log: StepLog | None = None, joints: JointModel = PUMASIM_JOINTS) -> np.ndarray:
    """Per joint, the largest |friction| that holds it still in the 0.8 s after the step: the
    equation error of the rows where the joint's dq is 0 at this row and the next (it sticks) [Nm].
    A sticking joint's friction can take any value up to the static level, so this is a lower bound
    on that level."""
    log = load_log() if log is None else log
    rows = fit_rows(log, 0.8)
    residual = equation_error(log, rows, joints)
    stuck = (log.dq[rows] == 0.0) & (log.dq[rows + 1] == 0.0)
    return np.array([np.max(np.abs(residual[stuck[:, j], j]), initial=0.0) for j in range(3)])


def replay_fit(x0: JointModel, log: StepLog | None = None, duration: float = RISE_DURATION) -> JointModel:
    """The output-error alternative: viscous, Coulomb and joint 1's extra inertia that minimise the
    replay's q error on the first ``duration`` s (``scipy.optimize.least_squares``, from ``x0``)."""
    log = load_log() if log is None else log
    law = Law(load_model(plant=Plant.PUMASIM))
    base = pumasim_plant(replace(x0, extra_inertia=(0.0, 0.0, 0.0)))
    upper = base.body("upper_arm").id
    inertia0 = base.body_inertia[upper].copy()
    n = round(duration / log.control_period)

    def plant(x: np.ndarray) -> mujoco.MjModel:
        model = base.__copy__()
        model.dof_damping[:], model.dof_frictionloss[:] = x[0:3], x[3:6]
        model.body_inertia[upper] = inertia0 + x[6]
        return model

    def residual(x: np.ndarray) -> np.ndarray:
        result = replay(plant(x), law, log, duration=duration)
        return (result.q - result.log_q)[:n].ravel() * 1e3  # mrad

    x = np.array([*x0.viscous, *x0.coulomb, x0.extra_inertia[0]])
    upper_bounds = np.array([100.0, 50.0, 5.0, 30.0, 10.0, 2.0, 5.0])
    solution = least_squares(residual, x, bounds=(np.zeros(7), upper_bounds), x_scale=np.maximum(np.abs(x), 0.1))
    s = solution.x
    return replace(x0, viscous=tuple(s[0:3]), coulomb=tuple(s[3:6]), extra_inertia=(float(s[6]), 0.0, 0.0))
