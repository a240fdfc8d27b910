"""Inertia-decoupled operational space control of the tool-tip pose (x, y, alpha).

    tau = J^T Lambda (ddx_d + Kv (dx_d - dx) + Kp (x_d - x) - J-dot dq) + C(q, dq) dq + G(q)
          [+ viscous dq + coulomb tanh(dq / eps)]

with J, J-dot dq of the task frame (``controllers.planar``: the formulas of ``puma_env.kinematics``),
M, C, G of the controller's nominal model, the alpha error wrapped to [-pi, pi), and
Lambda = (J M^-1 J^T)^-1 computed robustly: the damped inverse of the symmetric 3x3 matrix
A = J M^-1 J^T on its eigen-decomposition A = V diag(sigma) V^T,
Lambda = V diag(sigma / max(sigma^2, eps^2)) V^T. That is the exact inverse where every eigenvalue
is >= eps (``OSCConfig.singularity_damping``) and damped least squares with
lambda^2 = eps^2 - sigma^2 below it (continuous at eps, Lambda bounded by 1/eps): at a singular
pose the weak direction gets no task force instead of an unbounded one.

Per call (the benchmark runs it at 100 Hz and wants the loop >= 100x real time): where every
eigenvalue is certainly >= eps, Lambda is the exact inverse and J^T Lambda = M J^-1, so the task
term is M (J^-1 a), on Python floats with J^-1 by cofactors. The certificate is
eps * trace(Lambda) <= 1 (trace(Lambda) = sum 1/sigma_i >= 1/sigma_min), with
trace(Lambda) = sum_k (J^-1 e_k)^T M (J^-1 e_k). It fails only when sigma_min < 3 eps at worst
(equal eigenvalues); along the lab's paths, where the other two are >= 0.11, below 1.001 eps;
then the eigen-decomposition path runs. Both give the same Lambda wherever both apply.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from controllers.base import Trajectory
from controllers.common import NominalModelController
from controllers.config import OSCConfig
from controllers.nominal import NominalModel
from controllers.planar import jacobian_matrix, task_terms

_TWO_PI = 2.0 * math.pi


def wrap_angle(angle: float) -> float:
    """Angle wrapped to [-pi, pi) [rad]."""
    return (angle + math.pi) % _TWO_PI - math.pi


class DampedInverse:
    """Lambda = V diag(sigma / max(sigma^2, eps^2)) V^T of a symmetric 3x3 A (see the module doc).

    Uses ``mujoco.mju_eig3`` (Jacobi rotations to 1e-12) on preallocated buffers, several times
    cheaper than ``np.linalg.eigh`` on a 3x3 matrix.
    """

    def __init__(self, floor: float) -> None:
        if not math.isfinite(floor) or floor <= 0:
            raise ValueError(f"the eigenvalue floor must be a finite number > 0 [1/kg], got {floor!r}")
        self.floor = float(floor)
        self._floor_sq = self.floor**2
        self._eigval = np.zeros(3)
        self._eigvec = np.zeros(9)
        self._quat = np.zeros(4)
        self._vecs = self._eigvec.reshape(3, 3)  # a view: its columns are the eigenvectors

    def _gains(self, a: np.ndarray) -> np.ndarray:
        mujoco.mju_eig3(self._eigval, self._eigvec, self._quat, np.ascontiguousarray(a).ravel())
        w = self._eigval
        return w / np.maximum(w * w, self._floor_sq)

    def apply(self, a: np.ndarray, vector: np.ndarray) -> np.ndarray:
        """Lambda @ vector without forming Lambda."""
        gains = self._gains(a)
        return self._vecs @ (gains * (vector @ self._vecs))

    def matrix(self, a: np.ndarray) -> np.ndarray:
        """Lambda (a fresh array)."""
        gains = self._gains(a)
        return (self._vecs * gains) @ self._vecs.T


class OperationalSpaceController(NominalModelController):
    """OSC of (x, y, alpha) along a task-space trajectory (see the module doc for the law).

    Args:
        config: gains and options (``OSCConfig``; the defaults are the seed's Table 3 gains).
        nominal: the controller's own model; None builds ``NominalModel()`` (nominal parameters).
    """

    def __init__(self, config: OSCConfig = OSCConfig(), nominal: NominalModel | None = None) -> None:  # noqa: B008 (frozen)
        super().__init__(config, OSCConfig, nominal)
        self._inverse = DampedInverse(config.singularity_damping)
        # Python floats for the per-call arithmetic.
        self._floor = config.singularity_damping
        self._lengths = tuple(self.nominal.link_lengths)
        self._friction = config.friction_compensation
        self._viscous = tuple(self.nominal.viscous.tolist())
        self._coulomb = tuple(self.nominal.coulomb.tolist())
        self._inv_smoothing = 1.0 / config.friction_smoothing

    def reset(self, trajectory: Trajectory) -> None:
        self._start(trajectory, ("task",))

    def task_inertia(self, q: np.ndarray) -> np.ndarray:
        """The (damped) task-space inertia Lambda(q) this controller uses [kg; kg m^2 on alpha]."""
        q = np.asarray(q, dtype=float)
        if q.shape != (3,) or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be 3 finite angles [rad], got {q!r}")
        mass = self.nominal.mass_matrix(q)
        jac = jacobian_matrix(task_terms(q.tolist(), (0.0, 0.0, 0.0), self._lengths))
        return self._inverse.matrix(jac @ np.linalg.solve(mass, jac.T))

    def __call__(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Joint torques [Nm] at time t [s] and state q [rad], dq [rad/s], clipped to the limits."""
        t, q, dq = self._state(t, q, dq)
        xd, dxd, ddxd = self.trajectory.sample(t)
        nominal = self.nominal
        nominal.update(q, dq, inertia=True)
        w1, w2, w3 = dq_list = dq.tolist()
        kin = task_terms(q.tolist(), dq_list, self._lengths)
        (a0, a1, a2), (b0, b1, b2) = kin.jx, kin.jy
        kpx, kpy, kpa = self._kp
        kvx, kvy, kva = self._kv
        px, py, pa = xd.tolist()
        vx, vy, va = dxd.tolist()
        ddx, ddy, dda = ddxd.tolist()
        # The commanded task acceleration a = ddx_d + Kv (dx_d - J dq) + Kp (x_d - x) - J-dot dq.
        ax = ddx + kvx * (vx - (a0 * w1 + a1 * w2 + a2 * w3)) + kpx * (px - kin.x) - kin.jdot_dq_x
        ay = ddy + kvy * (vy - (b0 * w1 + b1 * w2 + b2 * w3)) + kpy * (py - kin.y) - kin.jdot_dq_y
        aa = dda + kva * (va - (w1 + w2 + w3)) + kpa * wrap_angle(pa - kin.alpha)
        m00, m01, m02, _, m11, m12, _, _, m22 = nominal.mass.ravel().tolist()
        g0, g1, g2 = nominal.qfrc_bias.tolist()
        # Cofactors of J = [[a0 a1 a2], [b0 b1 b2], [1 1 1]]: row k of C is det(J) * column k of J^-1.
        c00, c01, c02 = b1 - b2, b2 - b0, b0 - b1
        c10, c11, c12 = a2 - a1, a0 - a2, a1 - a0
        c20, c21, c22 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
        det = a0 * c00 + a1 * c01 + a2 * c02
        # det^2 * trace(Lambda) = sum over the rows c of C of c^T M c.
        e01, e02, e12 = 2.0 * m01, 2.0 * m02, 2.0 * m12  # off-diagonal terms count twice
        trace = (
            c00 * (m00 * c00 + e01 * c01 + e02 * c02)
            + c01 * (m11 * c01 + e12 * c02)
            + m22 * c02 * c02
            + c10 * (m00 * c10 + e01 * c11 + e02 * c12)
            + c11 * (m11 * c11 + e12 * c12)
            + m22 * c12 * c12
            + c20 * (m00 * c20 + e01 * c21 + e02 * c22)
            + c21 * (m11 * c21 + e12 * c22)
            + m22 * c22 * c22
        )
        if det != 0.0 and self._floor * trace <= det * det:
            inv_det = 1.0 / det
            u0 = (c00 * ax + c10 * ay + c20 * aa) * inv_det  # u = J^-1 a
            u1 = (c01 * ax + c11 * ay + c21 * aa) * inv_det
            u2 = (c02 * ax + c12 * ay + c22 * aa) * inv_det
            raw0 = m00 * u0 + m01 * u1 + m02 * u2 + g0
            raw1 = m01 * u0 + m11 * u1 + m12 * u2 + g1
            raw2 = m02 * u0 + m12 * u1 + m22 * u2 + g2
        else:
            jac = jacobian_matrix(kin)
            lam_a = self._inverse.apply(jac @ np.linalg.solve(nominal.mass, jac.T), np.array((ax, ay, aa)))
            f0, f1, f2 = (lam_a @ jac).tolist()
            raw0, raw1, raw2 = f0 + g0, f1 + g1, f2 + g2
        if self._friction:
            (v0, v1, v2), (c0, c1, c2), s = self._viscous, self._coulomb, self._inv_smoothing
            raw0 += v0 * w1 + c0 * math.tanh(w1 * s)
            raw1 += v1 * w2 + c1 * math.tanh(w2 * s)
            raw2 += v2 * w3 + c2 * math.tanh(w3 * s)
        return self._clip(t, q, dq, raw0, raw1, raw2)
