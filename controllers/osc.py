"""Inertia-decoupled operational space control of the tool-tip pose x = (x, y, alpha):

    tau = J^T Lambda (ddx_d + Kv (dx_d - J dq) + Kp (x_d - x) - J-dot dq) + C(q, dq) dq + G(q)
          [+ viscous dq + coulomb tanh(dq / eps)]

with x, J, J-dot of ``puma_env.kinematics``, M, C, G of the controller's nominal model, the alpha
error wrapped to [-pi, pi), over a batch of N envs.

Lambda = (J M^-1 J^T)^-1 is computed robustly: the damped inverse of the symmetric 3x3 matrix
A = J M^-1 J^T on its eigen-decomposition A = V diag(sigma) V^T,
Lambda = V diag(sigma / max(sigma^2, eps^2)) V^T. That is the exact inverse where every eigenvalue
is >= eps (``OSCConfig.singularity_damping``) and damped least squares with
lambda^2 = eps^2 - sigma^2 below it (continuous at eps, Lambda bounded by 1/eps): at a singular
pose the weak direction gets no task force instead of an unbounded one. J is square, so where it is
invertible the exact inverse is J^-T M J^-1, and its trace certifies it (``damped_task_inertia``).
"""

from __future__ import annotations

import numpy as np

from controllers.common import NominalModelController
from controllers.config import OSCConfig
from controllers.nominal import NominalModel
from puma_env import kinematics
from puma_env.kinematics import wrap_angle
from puma_env.trajectories.base import Samples
from puma_env.validation import check_real_array


def damped_inverse(a: np.ndarray, floor: float) -> np.ndarray:
    """V diag(sigma / max(sigma^2, floor^2)) V^T of symmetric positive semi-definite matrices a
    (..., 3, 3), on the eigen-decomposition a = V diag(sigma) V^T."""
    sigma, vectors = np.linalg.eigh(a)
    gains = sigma / np.maximum(sigma * sigma, floor * floor)
    return (vectors * gains[..., None, :]) @ vectors.swapaxes(-1, -2)


def damped_task_inertia(jac: np.ndarray, mass: np.ndarray, floor: float) -> np.ndarray:
    """Lambda = (J M^-1 J^T)^-1 of (N, 3, 3) Jacobians J and inertias M, damped (``damped_inverse``
    of A = J M^-1 J^T) where an eigenvalue of A is below ``floor``.

    J is square: where it is invertible, Lambda = J^-T M J^-1 exactly (one inverse and two products,
    no solve with M). Every eigenvalue sigma_i of A is >= floor when floor * trace(Lambda) <= 1
    (trace(Lambda) = sum 1/sigma_i >= 1/sigma_min), so the rows that pass keep this Lambda. The
    others, and a batch where some J is exactly singular, take the eigen-decomposition of A."""
    try:
        jac_inv = np.linalg.inv(jac)
    except np.linalg.LinAlgError:  # an exactly singular J: every row goes the damped way
        lam = np.empty_like(mass)
        certified = np.zeros(len(jac), dtype=bool)
    else:
        lam = jac_inv.swapaxes(-1, -2) @ mass @ jac_inv
        certified = floor * np.trace(lam, axis1=-2, axis2=-1) <= 1.0  # False for a non-finite trace
        if certified.all():
            return lam
    weak = ~certified
    jac_weak = jac[weak]
    inverse_inertia = jac_weak @ np.linalg.solve(mass[weak], jac_weak.swapaxes(-1, -2))  # A
    inverse_inertia = 0.5 * (inverse_inertia + inverse_inertia.swapaxes(-1, -2))  # exactly symmetric
    lam[weak] = damped_inverse(inverse_inertia, floor)
    return lam


class OperationalSpaceController(NominalModelController):
    """OSC of (x, y, alpha) along task-space trajectories (the law: the module doc,
    ``help(controllers.osc)``).

    Args:
        config: gains and options (``OSCConfig``; the defaults are the seed's Table 3 gains).
        nominal: the controller's own model; None builds ``NominalModel()`` (nominal parameters).
    """

    config_type: type[OSCConfig] = OSCConfig

    def __init__(self, config: OSCConfig = OSCConfig(), nominal: NominalModel | None = None) -> None:  # noqa: B008 (frozen)
        super().__init__(config, self.config_type, nominal)

    def _task_inertia(self, jac: np.ndarray, mass: np.ndarray) -> np.ndarray:
        """The damped Lambda = (J M^-1 J^T)^-1 (see the module doc)."""
        batch = (-1, 3, 3)
        lam = damped_task_inertia(jac.reshape(batch), mass.reshape(batch), self.config.singularity_damping)
        return lam.reshape(jac.shape)

    def task_inertia(self, q: np.ndarray) -> np.ndarray:
        """The (damped) task-space inertia Lambda(q) this controller uses [kg; kg m^2 on alpha],
        shape (..., 3, 3) for q of shape (..., 3)."""
        q = check_real_array("q", q)
        if q.ndim == 0 or q.shape[-1] != 3 or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be finite angles of shape (3,) or (N, 3) [rad], got {q!r}")
        jac = kinematics.jacobian(self.nominal.chain_angles(q), self.nominal.link_lengths)
        return self._task_inertia(jac, self.nominal.mass_matrix(q))

    def _task_acceleration(self, q: np.ndarray, dq: np.ndarray, desired: Samples) -> tuple[np.ndarray, np.ndarray]:
        """The commanded task acceleration ddx_d + Kv (dx_d - J dq) + Kp (x_d - x) - J-dot dq
        [m/s^2; rad/s^2 on alpha], shape (N, 3), and J (N, 3, 3), at the states the call checked."""
        x_d, dx_d, ddx_d = desired
        angles = self.nominal.chain_angles(q)
        x, jac, jdot_dq = kinematics.forward_jacobian_and_jdot_dq(angles, dq, self.nominal.link_lengths, check=False)
        dx = (jac @ dq[..., None])[..., 0]
        if self._tip is not None:  # a tracker's measurement: the pose loop closes on the real tip
            x, dx = self._tip
        error = x_d - x
        error[:, 2] = wrap_angle(error[:, 2])
        error_rate = dx_d - dx
        return ddx_d + self.kv * error_rate + self.kp * error - jdot_dq, jac

    def _law(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, desired: Samples) -> np.ndarray:
        mass, bias = self.nominal.dynamics(q, dq)
        return self._osc_torque(q, dq, desired, mass, bias)

    def _osc_torque(
        self, q: np.ndarray, dq: np.ndarray, desired: Samples, mass: np.ndarray, bias: np.ndarray
    ) -> np.ndarray:
        """tau = J^T Lambda a + C dq + G [+ f(dq)] with M and C dq + G (``bias``) given."""
        accel, jac = self._task_acceleration(q, dq, desired)
        force = (self._task_inertia(jac, mass) @ accel[..., None])[..., 0]  # Lambda a, the task force
        tau = (jac.swapaxes(-1, -2) @ force[..., None])[..., 0] + bias
        if self.config.friction_compensation:
            tau = tau + self.nominal.friction(dq, self.config.friction_smoothing)
        return tau
