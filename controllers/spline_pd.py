"""Joint-space PD with gravity compensation along a cubic spline (the sheet's B2):

    tau = -kp (q - q_d) - kv (dq - dq_d) + G(q)

over a batch of N envs.
After the spline's duration it holds the goal (the trajectory then gives q_d = q(t_f), dq_d = 0).
A task-space trajectory is first converted to joint space: inverse kinematics (elbow "down", the
lab's branch) at knots at most ``SplinePDConfig.knot_spacing`` apart, joint velocities
dq = J^-1 dx_d at the knots, and a Hermite cubic per interval (``CubicSegment.from_boundary``, the
seed's B1 formulas), which matches position and velocity at every knot exactly. The controller
refuses, at ``reset``, a path whose spline leaves a joint's range on its elbow branch (every task
preset on the elbow-up branch: q2 beyond 2.4 rad).
"""

from __future__ import annotations

import math

import numpy as np

from controllers.base import Trajectory, check_trajectory
from controllers.common import CHECK_DT, TracksJointTrajectories, check_joint_ranges, turned_into_ranges
from controllers.config import SplinePDConfig
from controllers.nominal import NominalModel
from puma_env.kinematics import Elbow, inverse, jacobian
from puma_env.model import LinkLengths, joint_ranges
from puma_env.trajectories import CubicSegment, JointSpline, min_duration_spline
from puma_env.trajectories.base import Samples
from puma_env.validation import check_number

_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)
_SINGULAR_DET = 1e-9  # m^2/rad^2: |det J| below this has no joint velocity for a task velocity


def task_to_joint_spline(
    trajectory: Trajectory,
    knot_spacing: float,
    elbow: Elbow = "down",
    lengths: LinkLengths | tuple[float, float, float] | None = None,
    offsets: np.ndarray | None = None,
    ranges: np.ndarray | None = None,
) -> JointSpline:
    """A joint-space spline through the inverse kinematics of a task-space trajectory.

    Knots are evenly spaced over [0, duration], at most ``knot_spacing`` [s] apart. ``lengths`` and
    ``offsets`` [rad] are the chain's: its tip is ``forward(q + offsets, lengths)`` (None: 0). With
    ``ranges`` (3, 2) [rad], the joints' ranges, each narrower than a turn, the knots are moved by
    whole turns (the same for all) to start nearest each range's middle, and the spline must stay
    within the ranges (``check_joint_ranges``, for the ``elbow`` branch). Raises ``ValueError`` if a
    knot is out of reach or at a singular configuration, or the spline leaves a range.
    """
    duration = check_trajectory(trajectory, ("task",), "task_to_joint_spline")
    knot_spacing = check_number("knot_spacing", knot_spacing, 0.0, strict=True, unit="s")
    intervals = max(1, math.ceil(duration / knot_spacing - 1e-9))
    times = np.linspace(0.0, duration, intervals + 1)
    poses, velocities, _ = trajectory.sample(times)
    offset = np.zeros(3) if offsets is None else np.asarray(offsets, dtype=float)
    q = np.unwrap(inverse(poses, elbow=elbow, lengths=lengths), axis=0) - offset  # arctan2 may jump by 2 pi
    if ranges is not None:
        ranges = np.asarray(ranges, dtype=float)
        q = q + (turned_into_ranges(q[0], ranges.mean(axis=1)) - q[0])  # 0 when q[0] is in range
    jac = jacobian(q + offset, lengths)
    det = np.linalg.det(jac)
    if np.any(np.abs(det) < _SINGULAR_DET):
        k = int(np.argmin(np.abs(det)))
        raise ValueError(
            f"the path passes a singular configuration at t = {times[k]:.3f} s (q = {q[k].round(4).tolist()}), "
            "where joint velocities are undefined"
        )
    dq = np.linalg.solve(jac, velocities[..., None])[..., 0]
    if duration == 0.0:
        spline = JointSpline((CubicSegment(q[0], _ZERO3, _ZERO3, _ZERO3, 0.0, 0.0),))
    else:
        spline = JointSpline(
            tuple(
                CubicSegment.from_boundary(q[k], q[k + 1], dq[k], dq[k + 1], times[k], times[k + 1])
                for k in range(intervals)
            )
        )
    if ranges is not None:
        grid = np.linspace(0.0, duration, max(2, math.ceil(duration / CHECK_DT) + 1))  # as computed torque's
        check_joint_ranges(grid, spline.sample(grid)[0], ranges, elbow)
    return spline


class JointSplineController(TracksJointTrajectories):
    """Joint PD + G(q) along joint-space cubic splines, over a batch of N envs (the module doc,
    ``help(controllers.spline_pd)``).

    Args:
        config: joint gains, knot spacing, elbow branch (``SplinePDConfig``).
        nominal: the controller's own model (for G); None builds ``NominalModel()``.
    """

    spaces = ("joint", "task")

    def __init__(self, config: SplinePDConfig = SplinePDConfig(), nominal: NominalModel | None = None) -> None:  # noqa: B008 (frozen)
        super().__init__(config, SplinePDConfig, nominal)

    @classmethod
    def for_move(
        cls,
        q0: np.ndarray,
        qf: np.ndarray,
        config: SplinePDConfig = SplinePDConfig(),  # noqa: B008 (frozen)
        dq_max: np.ndarray | None = None,
        ddq_max: np.ndarray | None = None,
        nominal: NominalModel | None = None,
    ) -> JointSplineController:
        """B2: a controller already reset on the minimum-duration cubic from q0 to qf [rad] within
        dq_max [rad/s] and ddq_max [rad/s^2] (``min_duration_spline``'s defaults when None). The
        B2c move is ``for_move(np.zeros(3), APPROACH_CONFIGURATION)``."""
        controller = cls(config, nominal)
        controller.reset(min_duration_spline(q0, qf, dq_max, ddq_max))
        return controller

    def _track(self, trajectory: Trajectory) -> Trajectory:
        """A task-space path becomes a joint spline (built once per distinct path)."""
        if trajectory.space != "task":
            return trajectory
        nominal = self.nominal
        return task_to_joint_spline(
            trajectory,
            self.config.knot_spacing,
            self.config.elbow,
            nominal.link_lengths,
            nominal.joint_offsets,
            joint_ranges(nominal.model),
        )

    def _law(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, desired: Samples) -> np.ndarray:
        q_d, dq_d, _ = desired
        gravity = self.nominal.dynamics(q, np.zeros_like(dq))[1]
        return -self.kp * (q - q_d) - self.kv * (dq - dq_d) + gravity
