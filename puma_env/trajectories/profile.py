"""C4's path-parameter profile: constant acceleration, cruise, constant deceleration of beta.

Parabolic blends (a trapezoidal rate): beta accelerates at ``max_accel`` until it turns at
``max_rate``, cruises, and decelerates at ``max_accel`` to rest at 2 pi ``turns``. The lab's case
(3 turns, 2 pi/5 rad/s, 2 pi/25 rad/s^2): blends of 5 s, beta(5) = pi, beta(15) = 5 pi,
beta(20) = 6 pi. When the turns are too few to reach ``max_rate`` (2 pi turns < max_rate^2 /
max_accel) the profile is triangular: accelerate for half the time, decelerate for the other
half, the peak rate below ``max_rate``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from puma_env.trajectories.base import as_positive, scalar_time, time_array


@dataclass(frozen=True)
class BlendProfile:
    """beta(t) from 0 to 2 pi turns [rad] with |beta-dot| <= max_rate [rad/s] and |beta-ddot| <=
    max_accel [rad/s^2], at rest at both ends."""

    turns: float = 3.0
    max_rate: float = 2.0 * math.pi / 5.0
    max_accel: float = 2.0 * math.pi / 25.0
    total_angle: float = field(init=False, compare=False)  # rad
    blend_time: float = field(init=False, compare=False)  # s, each of the two blends
    peak_rate: float = field(init=False, compare=False)  # rad/s, max_rate unless triangular
    duration: float = field(init=False, compare=False)  # s

    def __post_init__(self) -> None:
        turns = as_positive(self.turns, "turns", "turns")
        rate = as_positive(self.max_rate, "max_rate", "rad/s")
        accel = as_positive(self.max_accel, "max_accel", "rad/s^2")
        total = 2.0 * math.pi * turns
        if rate * rate / accel <= total:  # trapezoid: the blends (rate^2 / (2 accel) each) fit
            blend, peak = rate / accel, rate
            duration = total / rate + blend
        else:
            blend = math.sqrt(total / accel)
            peak, duration = accel * blend, 2.0 * blend
        for name, value in (
            ("turns", turns),
            ("max_rate", rate),
            ("max_accel", accel),
            ("total_angle", total),
            ("blend_time", blend),
            ("peak_rate", peak),
            ("duration", duration),
        ):
            object.__setattr__(self, name, value)

    @property
    def triangular(self) -> bool:
        return self.peak_rate < self.max_rate

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """(beta, beta-dot, beta-ddot) at a scalar time, held at rest outside [0, duration]."""
        a, tb, T = self.max_accel, self.blend_time, self.duration
        if t <= 0.0:
            return 0.0, 0.0, (a if t == 0.0 else 0.0)
        if t >= T:
            return self.total_angle, 0.0, (-a if t == T else 0.0)
        if t < tb:
            return 0.5 * a * t * t, a * t, a
        left = T - t
        if left < tb:
            return self.total_angle - 0.5 * a * left * left, a * left, -a
        return 0.5 * a * tb * tb + self.peak_rate * (t - tb), self.peak_rate, 0.0

    def evaluate_array(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``evaluate`` for a 1-d array of times."""
        a, tb, T = self.max_accel, self.blend_time, self.duration
        tc = np.clip(t, 0.0, T)
        left = T - tc
        rising, falling = tc < tb, left < tb  # a triangular profile has no cruise between them
        cruising = 0.5 * a * tb * tb + self.peak_rate * (tc - tb)
        braking = self.total_angle - 0.5 * a * left * left
        beta = np.where(rising, 0.5 * a * tc * tc, np.where(falling, braking, cruising))
        rate = np.where(rising, a * tc, np.where(falling, a * left, self.peak_rate))
        accel = np.where(rising, a, np.where(falling, -a, 0.0))
        outside = (t < 0.0) | (t > T)
        rate[outside] = 0.0
        accel[outside] = 0.0
        return beta, rate, accel

    def _call(self, t: float | np.ndarray, index: int) -> float | np.ndarray:
        ts = scalar_time(t)
        if ts is not None:
            return self.evaluate(ts)[index]
        return self.evaluate_array(time_array(t))[index]

    def beta(self, t: float | np.ndarray) -> float | np.ndarray:
        """Path angle [rad] (a float for a scalar t, an array for an array)."""
        return self._call(t, 0)

    def beta_dot(self, t: float | np.ndarray) -> float | np.ndarray:
        """Path rate [rad/s]."""
        return self._call(t, 1)

    def beta_ddot(self, t: float | np.ndarray) -> float | np.ndarray:
        """Path acceleration [rad/s^2]."""
        return self._call(t, 2)
