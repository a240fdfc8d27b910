"""The sheet's Jacobian-transpose operational space law (C2) with gravity compensation:

    tau = J^T (Kp e + Kv de) + G(q),   e = x_d - x,  de = dx_d - J dq   (x = (x, y, alpha))

with the alpha error wrapped to [-pi, pi), over a batch of N envs. No inertia model and no
feedforward of the desired acceleration: the gains act as a task-space spring-damper on the arm's
own (coupled, configuration-dependent) inertia, so the tracking error along a moving path is of
the order of the inertial and friction forces divided by Kp.
"""

from __future__ import annotations

import numpy as np

from controllers.common import NominalModelController
from controllers.config import JTConfig
from controllers.nominal import NominalModel
from puma_env import kinematics
from puma_env.kinematics import wrap_angle
from puma_env.trajectories.base import Samples


class JacobianTransposeController(NominalModelController):
    """tau = J^T (Kp e + Kv de) + G(q) along task-space trajectories.

    Args:
        config: task-space gains (``JTConfig``; defaults are the seed's Table 3 numbers).
        nominal: the controller's own model (for G); None builds ``NominalModel()``.
    """

    def __init__(self, config: JTConfig = JTConfig(), nominal: NominalModel | None = None) -> None:  # noqa: B008 (frozen)
        super().__init__(config, JTConfig, nominal)

    def _law(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, desired: Samples) -> np.ndarray:
        x_d, dx_d, _ = desired
        lengths, angles = self.nominal.link_lengths, self.nominal.chain_angles(q)
        x = kinematics.forward(angles, lengths)
        jac = kinematics.jacobian(angles, lengths)
        dx = (jac @ dq[..., None])[..., 0]
        if self._tip is not None:  # a tracker's measurement of the tip
            x, dx = self._tip
        error = x_d - x
        error[:, 2] = wrap_angle(error[:, 2])
        error_rate = dx_d - dx
        force = self.kp * error + self.kv * error_rate  # [N, N, Nm]
        return (jac.swapaxes(-1, -2) @ force[..., None])[..., 0] + self.nominal.dynamics(q, np.zeros_like(dq))[1]
