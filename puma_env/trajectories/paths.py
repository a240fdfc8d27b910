"""C5's paths: polylines traversed with a rest-to-rest quintic per segment.

Each segment from P_i to P_i+1 is p = P_i + s(u) (P_i+1 - P_i), u = (t - t_i) / T_i, with the
minimum-jerk time scaling s(u) = 10 u^3 - 15 u^4 + 6 u^5: the tool stops at every corner, so the
velocity is continuous (zero at the corners) and the acceleration continuous and bounded (zero at
the corners too, so the feedforward torque never jumps). The peak speed of a segment of length L
is 15/8 L / T, its peak acceleration 10/sqrt(3) L / T^2, so T_i is the shortest duration keeping
both within ``max_speed`` and ``max_accel``. Defaults: 0.2 m/s and 0.5 m/s^2, of the order of
the lab's circle (0.25 m/s, centripetal 0.32 m/s^2), which the arm tracks well inside its torque
limits. The orientation alpha stays fixed (0 = tool upright).
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from puma_env.trajectories.base import (
    Samples,
    Space,
    SplitSampling,
    as_finite,
    as_point,
    as_positive,
    hold_outside,
)
from puma_env.validation import check_whole

DEFAULT_MAX_SPEED = 0.2
"""Default peak tip speed of a polyline's segment [m/s] (``max_speed``)."""
DEFAULT_MAX_ACCEL = 0.5
"""Default peak tip acceleration of a polyline's segment [m/s^2] (``max_accel``)."""
_PEAK_RATE = 15.0 / 8.0  # max of s'(u)
_PEAK_ACCEL = 10.0 / math.sqrt(3.0)  # max of |s''(u)|


def segment_duration(length: float, max_speed: float, max_accel: float) -> float:
    """Shortest rest-to-rest quintic duration over ``length`` [m] within the speed and accel limits."""
    return max(_PEAK_RATE * length / max_speed, math.sqrt(_PEAK_ACCEL * length / max_accel))


@dataclass(frozen=True)
class PolylinePath(SplitSampling):
    """Straight segments through ``points`` (x, y) [m], stopping at each one, alpha fixed."""

    points: tuple[tuple[float, float], ...]
    orientation: float = 0.0  # rad
    max_speed: float = DEFAULT_MAX_SPEED  # m/s
    max_accel: float = DEFAULT_MAX_ACCEL  # m/s^2
    space: ClassVar[Space] = "task"
    duration: float = field(init=False, compare=False)  # s
    _starts: tuple[float, ...] = field(init=False, compare=False, repr=False)
    # per segment: (duration, x0, y0, dx, dy)
    _segments: tuple[tuple[float, ...], ...] = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        try:
            raw = list(self.points)
        except TypeError:
            raise ValueError(f"points must be a sequence of (x, y) points [m], got {self.points!r}") from None
        points = tuple(as_point(p, 2, f"points[{k}]") for k, p in enumerate(raw))
        if len(points) < 2:
            raise ValueError(f"a polyline needs at least 2 points, got {len(points)}")
        vmax = as_positive(self.max_speed, "max_speed", "m/s")
        amax = as_positive(self.max_accel, "max_accel", "m/s^2")
        starts, segments, t = [], [], 0.0
        for k, ((x0, y0), (x1, y1)) in enumerate(itertools.pairwise(points)):
            length = math.hypot(x1 - x0, y1 - y0)
            if length == 0.0:
                raise ValueError(f"points[{k}] and points[{k + 1}] coincide at {points[k]}: drop the repeat")
            duration = segment_duration(length, vmax, amax)
            starts.append(t)
            segments.append((duration, x0, y0, x1 - x0, y1 - y0))
            t += duration
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "orientation", as_finite(self.orientation, "orientation", "rad"))
        object.__setattr__(self, "max_speed", vmax)
        object.__setattr__(self, "max_accel", amax)
        object.__setattr__(self, "duration", t)
        object.__setattr__(self, "_starts", tuple(starts))
        object.__setattr__(self, "_segments", tuple(segments))

    def _sample_scalar(self, t: float) -> Samples:
        alpha = self.orientation
        if t <= 0.0 or t >= self.duration:
            x, y = self.points[0] if t <= 0.0 else self.points[-1]
            return np.array((x, y, alpha)), np.zeros(3), np.zeros(3)
        k = bisect.bisect_right(self._starts, t) - 1
        T, x0, y0, dx, dy = self._segments[k]
        u = (t - self._starts[k]) / T
        u2 = u * u
        w = 1.0 - u
        s = u2 * u * (10.0 - 15.0 * u + 6.0 * u2)
        ds = 30.0 * u2 * w * w / T
        dds = 60.0 * u * w * (1.0 - 2.0 * u) / (T * T)
        return (
            np.array((x0 + s * dx, y0 + s * dy, alpha)),
            np.array((ds * dx, ds * dy, 0.0)),
            np.array((dds * dx, dds * dy, 0.0)),
        )

    def _sample_array(self, t: np.ndarray) -> Samples:
        tc = np.clip(t, 0.0, self.duration)
        seg = np.asarray(self._segments)
        k = np.clip(np.searchsorted(self._starts, tc, side="right") - 1, 0, len(self._segments) - 1)
        T, x0, y0, dx, dy = (seg[k, j] for j in range(5))
        u = (tc - np.asarray(self._starts)[k]) / T
        w = 1.0 - u
        s = u**3 * (10.0 - 15.0 * u + 6.0 * u * u)
        ds = 30.0 * u * u * w * w / T
        dds = 60.0 * u * w * (1.0 - 2.0 * u) / (T * T)
        n = t.shape[0]
        p, dp, ddp = np.empty((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        p[:, 0], p[:, 1], p[:, 2] = x0 + s * dx, y0 + s * dy, self.orientation
        dp[:, 0], dp[:, 1] = ds * dx, ds * dy
        ddp[:, 0], ddp[:, 1] = dds * dx, dds * dy
        hold_outside(t, self.duration, dp, ddp)
        return p, dp, ddp


def line(
    start: Sequence[float] = (0.8, 0.35),
    end: Sequence[float] = (0.4, 0.35),
    repeats: int = 1,
    orientation: float = 0.0,
    max_speed: float = DEFAULT_MAX_SPEED,
    max_accel: float = DEFAULT_MAX_ACCEL,
) -> PolylinePath:
    """From ``start`` to ``end`` and back, ``repeats`` times. The default is the horizontal diameter
    of the lab's circle, starting where the circle starts."""
    check_whole("repeats", repeats)
    a, b = as_point(start, 2, "start"), as_point(end, 2, "end")
    return PolylinePath((a,) + (b, a) * repeats, orientation, max_speed, max_accel)


def polygon(
    center: Sequence[float] = (0.6, 0.35),
    radius: float = 0.2,
    sides: int = 4,
    start_angle: float = -math.pi / 4,
    orientation: float = 0.0,
    max_speed: float = DEFAULT_MAX_SPEED,
    max_accel: float = DEFAULT_MAX_ACCEL,
) -> PolylinePath:
    """A regular polygon inscribed in the circle (``center``, ``radius``), first corner at
    ``start_angle``, counter-clockwise, closed. The default is the axis-aligned square inscribed in
    the lab's circle (side 0.283 m), starting at its lower right corner."""
    if not isinstance(sides, int) or isinstance(sides, bool) or sides < 3:
        raise ValueError(f"sides must be an integer >= 3, got {sides!r}")
    cx, cy = as_point(center, 2, "center")
    r = as_positive(radius, "radius", "m")
    phi0 = as_finite(start_angle, "start_angle", "rad")
    angles = [phi0 + 2.0 * math.pi * k / sides for k in range(sides)]
    corners = [(cx + r * math.cos(phi), cy + r * math.sin(phi)) for phi in angles]
    return PolylinePath((*corners, corners[0]), orientation, max_speed, max_accel)
