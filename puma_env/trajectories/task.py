"""Task-space circles: C1 (constant rate) and C4 (the rate driven by a ``BlendProfile``).

x_d = c + r (cos beta, sin beta), alpha_d = orientation (fixed), in the task frame (x forward,
y up). By the chain rule, dx_d = r beta-dot (-sin beta, cos beta) and
ddx_d = r beta-ddot (-sin beta, cos beta) - r beta-dot^2 (cos beta, sin beta).

C1 starts moving at t = 0: its desired velocity jumps from rest (before 0) to r omega
(0.251 m/s for the lab's circle) at the start, as in the lab; the robot, at rest on the start
point, lags at first. C4's blended profile removes that jump (the point of C4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from numbers import Integral
from typing import ClassVar, Literal

import numpy as np

from puma_env.trajectories.base import (
    Samples,
    Space,
    as_finite,
    as_point,
    as_positive,
    hold_outside,
    scalar_time,
    time_array,
)
from puma_env.trajectories.profile import BlendProfile

LAB_CENTER = (0.6, 0.35)
"""The lab's circle's centre (x, y) [m] in the task frame."""
LAB_RADIUS = 0.2
"""The lab's circle's radius [m]."""
LAB_RATE = 2.0 * math.pi / 5.0
"""The lab's angular velocity on the circle [rad/s]: one turn in 5 s (C1's rate, C4's peak rate)."""


def _scalar(cx: float, cy: float, r: float, alpha: float, beta: float, rate: float, accel: float) -> Samples:
    c, s = math.cos(beta), math.sin(beta)
    rr = r * rate
    tangential, centripetal = r * accel, rr * rate
    return (
        np.array((cx + r * c, cy + r * s, alpha)),
        np.array((-rr * s, rr * c, 0.0)),
        np.array((-tangential * s - centripetal * c, tangential * c - centripetal * s, 0.0)),
    )


def _array(
    cx: float, cy: float, r: float, alpha: float, beta: np.ndarray, rate: np.ndarray, accel: np.ndarray
) -> Samples:
    c, s = np.cos(beta), np.sin(beta)
    n = beta.shape[0]
    p, dp, ddp = np.empty((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    p[:, 0], p[:, 1], p[:, 2] = cx + r * c, cy + r * s, alpha
    dp[:, 0], dp[:, 1] = -r * rate * s, r * rate * c
    centripetal = r * rate * rate
    ddp[:, 0] = -r * accel * s - centripetal * c
    ddp[:, 1] = r * accel * c - centripetal * s
    return p, dp, ddp


def _check_geometry(circle: Circle | BlendedCircle) -> None:
    """Validate and normalize the fields both circles share (frozen: set through object)."""
    object.__setattr__(circle, "center", as_point(circle.center, 2, "center"))
    object.__setattr__(circle, "radius", as_positive(circle.radius, "radius", "m"))
    object.__setattr__(circle, "start_angle", as_finite(circle.start_angle, "start_angle", "rad"))


@dataclass(frozen=True)
class Circle:
    """C1: beta = start_angle + angular_velocity t (the sign is the direction; + is counter-clockwise
    with x right and y up), for ``turns`` turns; duration = turns 2 pi / |angular_velocity|.

    Attributes:
        center: the centre (x, y) [m].
        radius: the radius [m].
        start_angle: beta at t = 0 [rad]; 0 starts at center + (radius, 0).
        angular_velocity: beta's rate [rad/s], not 0; its sign is the direction.
        orientation: the tool angle alpha_d [rad], fixed (0 = tool upright).
        turns: the number of turns, > 0.
        duration: turns 2 pi / |angular_velocity| [s], computed.
    """

    center: tuple[float, float] = LAB_CENTER
    radius: float = LAB_RADIUS
    start_angle: float = 0.0
    angular_velocity: float = LAB_RATE
    orientation: float = 0.0
    turns: float = 1.0
    space: ClassVar[Space] = "task"
    duration: float = field(init=False, compare=False)

    def __post_init__(self) -> None:
        _check_geometry(self)
        omega = as_finite(self.angular_velocity, "angular_velocity", "rad/s")
        if omega == 0.0:
            raise ValueError("angular_velocity must be nonzero [rad/s] (its sign is the direction), got 0")
        object.__setattr__(self, "angular_velocity", omega)
        object.__setattr__(self, "orientation", as_finite(self.orientation, "orientation", "rad"))
        object.__setattr__(self, "turns", as_positive(self.turns, "turns", "turns"))
        object.__setattr__(self, "duration", self.turns * 2.0 * math.pi / abs(omega))

    def sample(self, t: float | np.ndarray) -> Samples:
        cx, cy = self.center
        omega = self.angular_velocity
        ts = scalar_time(t)
        if ts is not None:
            if ts < 0.0:
                return _scalar(cx, cy, self.radius, self.orientation, self.start_angle, 0.0, 0.0)
            if ts > self.duration:
                end = self.start_angle + omega * self.duration
                return _scalar(cx, cy, self.radius, self.orientation, end, 0.0, 0.0)
            return _scalar(cx, cy, self.radius, self.orientation, self.start_angle + omega * ts, omega, 0.0)
        times = time_array(t)
        beta = self.start_angle + omega * np.clip(times, 0.0, self.duration)
        rate = np.full_like(beta, omega)
        out = _array(cx, cy, self.radius, self.orientation, beta, rate, np.zeros_like(beta))
        hold_outside(times, self.duration, out[1], out[2])
        return out


@dataclass(frozen=True)
class BlendedCircle:
    """C4: the circle's geometry with beta = start_angle + direction * profile.beta(t).

    Attributes:
        center: the centre (x, y) [m].
        radius: the radius [m].
        start_angle: beta at t = 0 [rad].
        direction: +1 counter-clockwise, -1 clockwise.
        orientation: the tool angle alpha_d [rad], fixed.
        profile: beta's rate profile (its duration is the circle's).
        duration: the profile's duration [s], computed.
    """

    center: tuple[float, float] = LAB_CENTER
    radius: float = LAB_RADIUS
    start_angle: float = 0.0
    direction: Literal[1, -1] = 1
    orientation: float = 0.0
    profile: BlendProfile = field(default_factory=BlendProfile)
    space: ClassVar[Space] = "task"
    duration: float = field(init=False, compare=False)

    def __post_init__(self) -> None:
        _check_geometry(self)
        if (
            isinstance(self.direction, bool)
            or not isinstance(self.direction, Integral)
            or self.direction not in (1, -1)
        ):
            raise ValueError(f"direction must be 1 (ccw) or -1 (clockwise), got {self.direction!r}")
        object.__setattr__(self, "direction", int(self.direction))
        object.__setattr__(self, "orientation", as_finite(self.orientation, "orientation", "rad"))
        if not isinstance(self.profile, BlendProfile):
            raise ValueError(f"profile must be a BlendProfile, got {self.profile!r}")
        object.__setattr__(self, "duration", self.profile.duration)

    def sample(self, t: float | np.ndarray) -> Samples:
        (cx, cy), r, alpha, d = self.center, self.radius, self.orientation, self.direction
        ts = scalar_time(t)
        if ts is not None:
            beta, rate, accel = self.profile.evaluate(ts)
            return _scalar(cx, cy, r, alpha, self.start_angle + d * beta, d * rate, d * accel)
        beta, rate, accel = self.profile.evaluate_array(time_array(t))
        return _array(cx, cy, r, alpha, self.start_angle + d * beta, d * rate, d * accel)


def blended_circle(
    center: tuple[float, float] = LAB_CENTER,
    radius: float = LAB_RADIUS,
    start_angle: float = 0.0,
    direction: Literal[1, -1] = 1,
    orientation: float = 0.0,
    turns: float = 3.0,
    max_rate: float = LAB_RATE,
    max_accel: float = 2.0 * math.pi / 25.0,
) -> BlendedCircle:
    """A ``BlendedCircle`` from flat arguments (the config form); the defaults are the lab's C4."""
    profile = BlendProfile(turns, max_rate, max_accel)
    return BlendedCircle(center, radius, start_angle, direction, orientation, profile)
