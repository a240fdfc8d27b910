"""Joint-space computed-torque control (inverse dynamics with PD on the joint error):

    tau = M(q) (ddq_d + Kv (dq_d - dq) + Kp (q_d - q)) + C(q, dq) dq + G(q) [+ viscous dq + coulomb tanh(dq / eps)]

with M, C, G and the friction of the controller's nominal model, over a batch of N envs. A task-space
path becomes its joint trajectory by exact inverse kinematics at every sampled instant
(``InverseKinematicsPath``: no spline in between), so q_d, dq_d and ddq_d are the path's own:
q_d = IK(x_d), dq_d = J^-1 dx_d, ddq_d = J^-1 (ddx_d - J-dot dq_d). With an exact model the joint
errors obey e'' + Kv e' + Kp e = 0 per joint.

The joint error is the plain difference q_d - q, not wrapped to [-pi, pi): each joint turns within
its range (joint 1 +-120 deg, ``puma_env.model.joint_ranges``), an interval narrower than a turn, so
the way from q to q_d is the one inside it, and an error over pi (a start far off the path) wrapped
would drive the joint the other way, into its limit. The inverse kinematics' angles (from arctan2,
a turn off at will) are moved by whole turns into each joint's range, so q_d lies in it wherever
the path can be reached within it; a path whose q_d leaves a range on the configured elbow branch
(every task preset on the elbow-up branch: q2 beyond 2.4 rad) is refused at ``reset``, naming the instant.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.base import Trajectory
from controllers.common import CHECK_DT, TracksJointTrajectories, check_joint_ranges, turned_into_ranges
from controllers.config import ComputedTorqueConfig
from controllers.nominal import NominalModel
from puma_env.kinematics import Elbow, inverse, jacobian, jacobian_dot
from puma_env.model import LinkLengths, joint_ranges
from puma_env.trajectories.base import Samples
from puma_env.trajectories.tabulated import TabulatedTrajectory

_SINGULAR_DET = 1e-9  # m^2/rad^2: |det J| below this has no joint velocity for a task velocity


class InverseKinematicsPath:
    """The joint trajectory (q_d, dq_d, ddq_d) of a task-space path by inverse kinematics on one
    elbow branch, sampled like any ``Trajectory`` (``space = "joint"``). ``lengths`` and ``offsets``
    [rad] are the chain's: its tip is ``forward(q + offsets, lengths)`` (None: 0). ``ranges`` (3, 2)
    [rad], each narrower than a turn, are the joints' (None: the nominal model's): q_d is moved by
    whole turns to the angle nearest each range's middle, so it lies in the range when any turn of
    it does."""

    space = "joint"

    def __init__(
        self,
        path: Trajectory,
        elbow: Elbow,
        lengths: LinkLengths,
        offsets: np.ndarray | None = None,
        ranges: np.ndarray | None = None,
    ) -> None:
        self.path, self.elbow, self.lengths = path, elbow, lengths
        self.offsets = np.zeros(3) if offsets is None else np.asarray(offsets, dtype=float)
        self.middles = np.mean(joint_ranges() if ranges is None else ranges, axis=-1)  # (3,) [rad]
        self.duration = float(path.duration)

    def sample(self, t: float | np.ndarray) -> Samples:
        pose, velocity, acceleration = (np.asarray(v, dtype=float) for v in self.path.sample(t))
        try:
            q_chain = inverse(pose, elbow=self.elbow, lengths=self.lengths)  # the chain's angles q + offsets
        except ValueError as error:
            where = f" at t = {float(t):.3f} s" if np.ndim(t) == 0 else ""
            raise ValueError(f"the path leaves the arm's reach{where}: {error}") from None
        jac = jacobian(q_chain, self.lengths)
        det = np.abs(np.linalg.det(jac))
        if np.any(det < _SINGULAR_DET):
            at = float(t) if np.ndim(t) == 0 else float(np.asarray(t)[np.argmin(det)])
            raise ValueError(
                f"the path passes a singular configuration at t = {at:.3f} s, where joint velocities are undefined"
            )
        dq = np.linalg.solve(jac, velocity[..., None])[..., 0]
        jdot_dq = (jacobian_dot(q_chain, dq, self.lengths) @ dq[..., None])[..., 0]
        ddq = np.linalg.solve(jac, (acceleration - jdot_dq)[..., None])[..., 0]
        return turned_into_ranges(q_chain - self.offsets, self.middles), dq, ddq


class ComputedTorqueController(TracksJointTrajectories):
    """Computed-torque control along joint trajectories or the inverse kinematics of task paths
    (the module doc, ``help(controllers.computed_torque)``), over a batch of N envs.

    Args:
        config: joint gains, friction compensation, elbow branch (``ComputedTorqueConfig``).
        nominal: the controller's own model; None builds ``NominalModel()`` (nominal parameters).
    """

    spaces = ("joint", "task")

    def __init__(
        self,
        config: ComputedTorqueConfig = ComputedTorqueConfig(),  # noqa: B008 (frozen)
        nominal: NominalModel | None = None,
    ) -> None:
        super().__init__(config, ComputedTorqueConfig, nominal)

    def _track(self, trajectory: Trajectory) -> Trajectory:
        """A task-space path becomes its inverse-kinematics joint trajectory; one out of reach or
        through a singular configuration (on a 10 ms grid) is refused here, naming the instant. A
        tabulated path's joint trajectory is tabulated at its instants, in the grid's call."""
        if trajectory.space != "task":
            return trajectory
        nominal = self.nominal
        path = InverseKinematicsPath(
            trajectory, self.config.elbow, nominal.link_lengths, nominal.joint_offsets, joint_ranges(nominal.model)
        )
        # Out of reach or singular anywhere on a 10 ms grid: refused now, not at that step of the episode.
        grid = np.linspace(0.0, path.duration, max(2, math.ceil(path.duration / CHECK_DT) + 1))
        tabulated = trajectory.times if isinstance(trajectory, TabulatedTrajectory) else grid[:0]
        try:
            samples = path.sample(np.concatenate((grid, tabulated)))
        except ValueError:
            for t in grid.tolist():
                path.sample(t)  # raises at the first instant that fails, naming it
            if tabulated.size:
                path.sample(tabulated)  # else at the instants, as tabulating them alone did
            raise
        check_joint_ranges(grid, samples[0][: grid.size], joint_ranges(nominal.model), self.config.elbow)
        if not tabulated.size:
            return path
        return TabulatedTrajectory(path, tabulated, tuple(s[grid.size :] for s in samples))  # type: ignore[arg-type]

    def _law(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, desired: Samples) -> np.ndarray:
        q_d, dq_d, ddq_d = desired
        mass, bias = self.nominal.dynamics(q, dq)
        accel = ddq_d + self.kv * (dq_d - dq) + self.kp * (q_d - q)
        tau = (mass @ accel[..., None])[..., 0] + bias
        if self.config.friction_compensation:
            tau = tau + self.nominal.friction(dq, self.config.friction_smoothing)
        return tau
