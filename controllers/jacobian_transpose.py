"""The sheet's Jacobian-transpose operational space law (C2) with gravity compensation:

    tau = J^T (Kp e + Kv de) + G(q),   e = x_d - x,  de = dx_d - J dq   (x = (x, y, alpha))

with the alpha error wrapped to [-pi, pi). No inertia model and no feedforward of the desired
acceleration: the gains act as a task-space spring-damper on the arm's own (coupled, configuration
-dependent) inertia, so the tracking error along a moving path is of the order of the inertial and
friction forces divided by Kp.
"""

from __future__ import annotations

import numpy as np

from controllers.base import Trajectory
from controllers.common import NominalModelController
from controllers.config import JTConfig
from controllers.nominal import NominalModel
from controllers.osc import wrap_angle
from controllers.planar import task_terms

_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)
_ZERO_VELOCITY = (0.0, 0.0, 0.0)


class JacobianTransposeController(NominalModelController):
    """tau = J^T (Kp e + Kv de) + G(q) along a task-space trajectory.

    Args:
        config: task-space gains (``JTConfig``; defaults are the seed's Table 3 numbers).
        nominal: the controller's own model (for G); None builds ``NominalModel()``.
    """

    def __init__(self, config: JTConfig = JTConfig(), nominal: NominalModel | None = None) -> None:  # noqa: B008 (frozen)
        super().__init__(config, JTConfig, nominal)
        self._lengths = tuple(self.nominal.link_lengths)

    def reset(self, trajectory: Trajectory) -> None:
        self._start(trajectory, ("task",))

    def __call__(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Joint torques [Nm] at time t [s] and state q [rad], dq [rad/s], clipped to the limits."""
        t, q, dq = self._state(t, q, dq)
        xd, dxd, _ = self.trajectory.sample(t)
        nominal = self.nominal
        nominal.update(q, _ZERO3, inertia=False)  # zero velocity: the bias is G(q)
        w1, w2, w3 = dq.tolist()
        kin = task_terms(q.tolist(), _ZERO_VELOCITY, self._lengths)  # J-dot dq is not needed
        (a0, a1, a2), (b0, b1, b2) = kin.jx, kin.jy
        kpx, kpy, kpa = self._kp
        kvx, kvy, kva = self._kv
        px, py, pa = xd.tolist()
        vx, vy, va = dxd.tolist()
        fx = kpx * (px - kin.x) + kvx * (vx - (a0 * w1 + a1 * w2 + a2 * w3))
        fy = kpy * (py - kin.y) + kvy * (vy - (b0 * w1 + b1 * w2 + b2 * w3))
        fa = kpa * wrap_angle(pa - kin.alpha) + kva * (va - (w1 + w2 + w3))
        g0, g1, g2 = nominal.qfrc_bias.tolist()
        return self._clip(
            t, q, dq, a0 * fx + b0 * fy + fa + g0, a1 * fx + b1 * fy + fa + g1, a2 * fx + b2 * fy + fa + g2
        )
