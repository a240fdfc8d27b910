"""The tracking observation over a batch of envs (the table in ``PumaTrackEnv``'s docstring)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from puma_env import kinematics
from puma_env.model import LinkLengths

# Observation scales: each entry of order one along the lab's tasks (python -m train.studies.observation_scales).
OBS_ORIGIN = (0.6, 0.35)  # m, the lab's circle centre: task positions are observed relative to it
POSITION_OBS_SCALE = 5.0  # 1/m
JOINT_VELOCITY_OBS_SCALE = 0.3  # s/rad
TASK_VELOCITY_OBS_SCALE = 2.0  # s/m
TASK_ACCELERATION_OBS_SCALE = 0.5  # s^2/m
POSITION_ERROR_OBS_SCALE = 50.0  # 1/m, clipped to +-ERROR_OBS_CLIP
VELOCITY_ERROR_OBS_SCALE = 5.0  # s/m, clipped to +-ERROR_OBS_CLIP
ERROR_OBS_CLIP = 5.0
OBS_SIZE = 31
# The pose error's integral over the episode (opt-in): 1 mm (or 1 mrad) held for 1 s reads 1, so
# the sub-millimetre bias a payload leaves under OSC reads of order one within seconds.
ERROR_INTEGRAL_OBS_SCALE = 1000.0  # 1/(m s), 1/(rad s); clipped to +-ERROR_OBS_CLIP

# The table's scale and offset per entry: observation = scale * (raw - offset), errors clipped.
_P, _V, _A = POSITION_OBS_SCALE, TASK_VELOCITY_OBS_SCALE, TASK_ACCELERATION_OBS_SCALE
_E, _DE, _J = POSITION_ERROR_OBS_SCALE, VELOCITY_ERROR_OBS_SCALE, JOINT_VELOCITY_OBS_SCALE
_POSE = (_P, _P, 1.0)  # x, y [m] and alpha [rad]
OBS_SCALE = np.array(
    [(1.0,) * 3, (1.0,) * 3, (_J,) * 3, _POSE, (_V,) * 3, _POSE, (_V,) * 3, (_A,) * 3, (_E,) * 3, (_DE,) * 3]
).ravel()
OBS_SCALE = np.append(OBS_SCALE, 1.0)  # time left
OBS_OFFSET = np.zeros(OBS_SIZE)
OBS_OFFSET[[9, 10, 15, 16]] = OBS_ORIGIN * 2  # tip and desired positions relative to the centre
ERROR_SLICE = slice(24, 30)


class Tracking(NamedTuple):
    """Where the tips are and should be, each row one env."""

    x: np.ndarray  # (N, 3) tip pose (x, y, alpha) [m, m, rad]
    dx: np.ndarray  # (N, 3) tip velocity
    pose_error: np.ndarray  # (N, 3) x - x_d, alpha error wrapped to [-pi, pi)
    velocity_error: np.ndarray  # (N, 3) dx - dx_d
    position_error: np.ndarray  # (N,) |e_xy| [m]
    orientation_error: np.ndarray  # (N,) |e_alpha| [rad]


def track(q: np.ndarray, dq: np.ndarray, desired: np.ndarray, lengths: LinkLengths) -> Tracking:
    """Tip pose and velocity by the task-frame kinematics, and their errors against ``desired``
    (N, 9): x_d, dx_d, ddx_d."""
    x, dx = kinematics.forward_and_velocity(q, dq, lengths, check=False)  # the plant's finite states
    pose_error = x - desired[:, 0:3]
    pose_error[:, 2] = kinematics.wrap_angle(pose_error[:, 2])
    velocity_error = dx - desired[:, 3:6]
    return Tracking(
        x=x,
        dx=dx,
        pose_error=pose_error,
        velocity_error=velocity_error,
        position_error=np.hypot(pose_error[:, 0], pose_error[:, 1]),
        orientation_error=np.abs(pose_error[:, 2]),
    )


def observe(
    q: np.ndarray,
    dq: np.ndarray,
    desired: np.ndarray,
    tracking: Tracking,
    time_left: np.ndarray,
    error_gain: float = 1.0,
) -> np.ndarray:
    """The (N, 31) observation; ``time_left`` is 1 - t / duration, at least 0; ``error_gain``
    multiplies the scales of the pose and velocity errors before their clip."""
    raw = np.concatenate(
        (np.sin(q), np.cos(q), dq, tracking.x, tracking.dx, desired, tracking.pose_error, tracking.velocity_error,
         time_left[:, None]),
        axis=1,
    )  # fmt: skip
    obs = OBS_SCALE * (raw - OBS_OFFSET)
    errors = obs[:, ERROR_SLICE]  # a view: scaled and clipped in place
    errors *= error_gain
    errors.clip(-ERROR_OBS_CLIP, ERROR_OBS_CLIP, out=errors)
    return obs


def observe_integral(error_integral: np.ndarray) -> np.ndarray:
    """The (N, 3) observed integral of the pose error (x - x_d, y - y_d, alpha - alpha_d) [m s, rad s]."""
    return (ERROR_INTEGRAL_OBS_SCALE * error_integral).clip(-ERROR_OBS_CLIP, ERROR_OBS_CLIP)
