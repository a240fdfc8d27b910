"""A controller of your own in the scorecard, beside the built-in ones:

    puma-eval --controllers osc docs/examples/my_controller.py:ComputedTorquePD

The controller protocol, over a batch of N envs (one call for all of them):

    reset(trajectories, env_ids=None)   # the N envs' task-space paths (or those of env_ids)
    tau = ctrl(t, q, dq)                # t (N,) [s], q (N, 3) [rad], dq (N, 3) [rad/s] -> (N, 3) [Nm]

This one is a joint-space computed-torque PD on the elbow-down inverse kinematics of the path:
tau = M(q) (ddq_d + Kv (dq_d - dq) + Kp (q_d - q)) + C(q, dq) dq + G(q), with the dynamics of the
controllers' own nominal model, clipped to the torque limits. Near a singular pose (the elbow
straight) the path's joint rates come from a damped inverse of the Jacobian, not an exact solve.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from controllers import NominalModel, damped_inverse
from controllers.base import clip_torques
from controllers.common import TrajectoryBatch
from puma_env import kinematics
from puma_env.model import joint_ranges
from puma_env.trajectories import Trajectory

Gains = tuple[float, float, float]


class ComputedTorquePD:
    """tau = M (ddq_d + Kv de + Kp e) + C dq + G, e = q_d - q, on the path's inverse kinematics.

    Args:
        kp: stiffness per joint [1/s^2] (400: a 20 rad/s loop).
        kv: damping per joint [1/s] (40: critically damped, 2 sqrt(kp)).
        singular_floor: the eigenvalue of J J^T [m^2/rad^2] below which J's inverse is damped
            (1e-4: a singular value of J under 0.01 m/rad, what A4 calls near-singular; the
            lab's paths and the test set stay above it, so they get the exact inverse).
    """

    def __init__(
        self, kp: Gains = (400.0, 400.0, 400.0), kv: Gains = (40.0, 40.0, 40.0), singular_floor: float = 1e-4
    ) -> None:
        self.kp, self.kv, self.singular_floor = np.array(kp), np.array(kv), singular_floor
        self.model = NominalModel()
        self.middles = joint_ranges().mean(axis=1)  # rad: the middle of each joint's range
        self.paths: TrajectoryBatch | None = None
        self.saturated = np.zeros((1, 3), dtype=bool)  # where the last call's law exceeded a limit

    def reset(self, trajectories: Sequence[Trajectory], env_ids: Sequence[int] | None = None) -> None:
        if env_ids is None or self.paths is None:
            self.paths = TrajectoryBatch(trajectories, track=lambda path: path)  # sampled in one call a step
        else:
            self.paths.replace(np.asarray(env_ids), trajectories)

    def __call__(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        x_d, dx_d, ddx_d = self.paths.sample(np.asarray(t, dtype=float))  # each (N, 3)
        q_d = kinematics.inverse(x_d, elbow="down")  # joint targets of the task path
        q_d += 2 * np.pi * np.round((self.middles - q_d) / (2 * np.pi))  # whole turns into the joints' ranges
        jac = kinematics.jacobian(q_d)
        jac_inv = jac.swapaxes(-1, -2) @ damped_inverse(jac @ jac.swapaxes(-1, -2), self.singular_floor)
        dq_d = (jac_inv @ dx_d[..., None])[..., 0]  # dx = J dq
        jdot_dq = (kinematics.jacobian_dot(q_d, dq_d) @ dq_d[..., None])[..., 0]
        ddq_d = (jac_inv @ (ddx_d - jdot_dq)[..., None])[..., 0]  # ddx = J ddq + J-dot dq
        mass, bias = self.model.dynamics(q, dq)  # M (N, 3, 3); C dq + G (N, 3)
        accel = ddq_d + self.kv * (dq_d - dq) + self.kp * (q_d - q)
        tau, self.saturated = clip_torques((mass @ accel[..., None])[..., 0] + bias, self.model.torque_limits)
        return tau
