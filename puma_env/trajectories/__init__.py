"""The lab's trajectories (B1, B2, C1, C4, C5), presets, configs and the feasibility check.

Every trajectory has ``duration`` [s], ``space`` ("joint" or "task") and
``sample(t) -> (p, dp, ddp)``: arrays of shape (3,) for a scalar t, (len(t), 3) for an array;
joint trajectories give q [rad], task trajectories (x, y, alpha) [m, m, rad] in the task frame.
Outside [0, duration] they hold the start or end point at rest.
"""

from puma_env.trajectories.base import Samples, Space, Trajectory
from puma_env.trajectories.feasibility import Extreme, FeasibilityReport, check_feasible, sample_times
from puma_env.trajectories.joint import (
    APPROACH_CONFIGURATION,
    B1_POINTS,
    B1_TIMES,
    DEFAULT_DDQ_MAX,
    DEFAULT_DQ_MAX,
    CubicSegment,
    JointSpline,
    approach_move,
    lab_via_point_spline,
    min_duration,
    min_duration_spline,
    via_point_spline,
    via_point_velocities,
)
from puma_env.trajectories.letters import LETTERS, word_path, word_points
from puma_env.trajectories.paths import (
    DEFAULT_MAX_ACCEL,
    DEFAULT_MAX_SPEED,
    PolylinePath,
    line,
    polygon,
    segment_duration,
)
from puma_env.trajectories.presets import (
    CONFIG_TYPES,
    JOINT_PRESET_NAMES,
    PRESET_NAMES,
    load_trajectory,
    preset,
    trajectory_from_config,
)
from puma_env.trajectories.profile import BlendProfile
from puma_env.trajectories.tabulated import TabulatedTrajectory
from puma_env.trajectories.task import BlendedCircle, Circle, blended_circle

__all__ = [
    "APPROACH_CONFIGURATION",
    "B1_POINTS",
    "B1_TIMES",
    "CONFIG_TYPES",
    "DEFAULT_DDQ_MAX",
    "DEFAULT_DQ_MAX",
    "DEFAULT_MAX_ACCEL",
    "DEFAULT_MAX_SPEED",
    "JOINT_PRESET_NAMES",
    "LETTERS",
    "PRESET_NAMES",
    "BlendProfile",
    "BlendedCircle",
    "Circle",
    "CubicSegment",
    "Extreme",
    "FeasibilityReport",
    "JointSpline",
    "PolylinePath",
    "Samples",
    "Space",
    "TabulatedTrajectory",
    "Trajectory",
    "approach_move",
    "blended_circle",
    "check_feasible",
    "lab_via_point_spline",
    "line",
    "load_trajectory",
    "min_duration",
    "min_duration_spline",
    "polygon",
    "preset",
    "sample_times",
    "segment_duration",
    "trajectory_from_config",
    "via_point_spline",
    "via_point_velocities",
    "word_path",
    "word_points",
]
