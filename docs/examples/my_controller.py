"""A controller of your own in the scorecard, beside the built-in ones:

    puma-eval --controllers osc docs/examples/my_controller.py:ComputedTorquePD

The controller protocol, over a batch of N envs (one call for all of them):

    reset(trajectories, env_ids=None)   # the N envs' task-space paths (or those of env_ids)
    tau = ctrl(t, q, dq)                # t (N,) [s], q (N, 3) [rad], dq (N, 3) [rad/s] -> (N, 3) [Nm]

This one is a joint-space computed-torque PD on the elbow-down inverse kinematics of the path:
tau = M(q) (ddq_d + Kv (dq_d - dq) + Kp (q_d - q)) + C(q, dq) dq + G(q), with the dynamics of the
controllers' own nominal model.
"""

from __future__ import annotations

import numpy as np

from controllers import NominalModel
from puma_env import kinematics
from puma_env.model import joint_ranges

KP = np.array([400.0, 400.0, 400.0])  # 1/s^2: a 20 rad/s loop per joint
KV = np.array([40.0, 40.0, 40.0])  # 1/s: critically damped (2 sqrt(kp))
MIDDLES = joint_ranges().mean(axis=1)  # rad: the middle of each joint's range


class ComputedTorquePD:
    """tau = M (ddq_d + Kv de + Kp e) + C dq + G, e = q_d - q, on the path's inverse kinematics."""

    def __init__(self) -> None:
        self.model = NominalModel()
        self.paths: list = []

    def reset(self, trajectories, env_ids=None) -> None:
        if env_ids is None:
            self.paths = list(trajectories)
        else:
            for i, path in zip(env_ids, trajectories, strict=True):
                self.paths[int(i)] = path

    def __call__(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        samples = [path.sample(float(ti)) for path, ti in zip(self.paths, t, strict=True)]
        x_d, dx_d, ddx_d = (np.array([s[k] for s in samples]) for k in range(3))
        q_d = kinematics.inverse(x_d, elbow="down")  # joint targets of the task path
        q_d += 2 * np.pi * np.round((MIDDLES - q_d) / (2 * np.pi))  # whole turns into the joints' ranges
        jac = kinematics.jacobian(q_d)
        dq_d = np.linalg.solve(jac, dx_d[..., None])[..., 0]  # dx = J dq
        jdot_dq = (kinematics.jacobian_dot(q_d, dq_d) @ dq_d[..., None])[..., 0]
        ddq_d = np.linalg.solve(jac, (ddx_d - jdot_dq)[..., None])[..., 0]  # ddx = J ddq + J-dot dq
        mass, bias = self.model.dynamics(q, dq)  # M (N, 3, 3); C dq + G (N, 3)
        accel = ddq_d + KV * (dq_d - dq) + KP * (q_d - q)
        return (mass @ accel[..., None])[..., 0] + bias
