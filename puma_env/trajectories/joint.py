"""Joint-space cubic splines: the B1 via-point spline and the B2 minimum-duration move.

A segment is the seed's cubic in local time tau = t - t0 (B1: u1 in t, u2 in t - t_via):
q(t) = a0 + a1 tau + a2 tau^2 + a3 tau^3 per joint, so each a_k is an array of 3 (one per joint).

Default joint limits of ``min_duration_spline`` (the simulator's dqmax/ddqmax are unknown):
``DEFAULT_DQ_MAX = (1.0, 1.0, 2.0)`` rad/s and ``DEFAULT_DDQ_MAX = (2.0, 2.0, 4.0)`` rad/s^2.
Why these: the model's inertia about each joint (diagonal of M, reflected motor inertia included)
is at most 8.5, 1.5 and 0.19 kg m^2, so the limits ask for at most about 17, 3 and 1 Nm of
acceleration torque; viscous plus Coulomb friction at full speed add 12.5, 6.2 and 1.1 Nm and
gravity at most 57, 15 and 0.3 Nm. The worst sum (87, 24 and 2 Nm) stays well inside 156.4, 89.4
and 20.1 Nm, leaving a B2 PD law most of the torque range for feedback. The wrist is light, hence
twice the limits on joint 3. They are of the order of the PUMA 560's own joint speeds (a few
rad/s). ``check_feasible`` confirms the B2c move with inverse dynamics (39 % of joint 1's limit).
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from puma_env.trajectories.base import Samples, Space, SplitSampling, hold_outside
from puma_env.validation import check_real_array

DEFAULT_DQ_MAX = (1.0, 1.0, 2.0)
"""``min_duration_spline``'s default joint speed limits [rad/s] (why these: the module doc)."""
DEFAULT_DDQ_MAX = (2.0, 2.0, 4.0)
"""``min_duration_spline``'s default joint acceleration limits [rad/s^2]."""

B1_POINTS = ((0.0, 0.0, 0.0), (-math.pi / 4, math.pi / 2, 0.0), (-math.pi / 2, math.pi / 4, 0.0))
"""B1, the lab's via-point task: its three joint configurations q [rad] (start, via point, end)."""
B1_TIMES = (0.0, 2.5, 5.0)
"""B1's times [s] at ``B1_POINTS``."""
APPROACH_CONFIGURATION = (0.096, 0.967, -1.061)
"""B2c's goal, the sheet's q_d [rad]: ``approach_move`` goes there from q = 0."""

_TIME_EPS = 1e-12


def _vec3(value: object, name: str) -> np.ndarray:
    arr = check_real_array(name, value).copy()  # its own copy: frozen below
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class CubicSegment:
    """q(t) = a0 + a1 (t - t0) + a2 (t - t0)^2 + a3 (t - t0)^3 for t0 <= t <= tf, per joint."""

    a0: np.ndarray
    a1: np.ndarray
    a2: np.ndarray
    a3: np.ndarray
    t0: float
    tf: float

    def __post_init__(self) -> None:
        for name in ("a0", "a1", "a2", "a3"):
            object.__setattr__(self, name, _vec3(getattr(self, name), name))
        t0, tf = float(self.t0), float(self.tf)
        if not (math.isfinite(t0) and math.isfinite(tf)) or tf < t0:
            raise ValueError(f"a segment needs finite times, tf >= t0, got t0={self.t0!r}, tf={self.tf!r}")
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "tf", tf)

    @classmethod
    def from_boundary(
        cls, q0: ArrayLike, qf: ArrayLike, dq0: ArrayLike, dqf: ArrayLike, t0: float, tf: float
    ) -> CubicSegment:
        """The cubic with q(t0) = q0, q(tf) = qf, dq(t0) = dq0, dq(tf) = dqf (the seed's B1 formulas)."""
        q0, qf, dq0, dqf = (_vec3(v, n) for v, n in ((q0, "q0"), (qf, "qf"), (dq0, "dq0"), (dqf, "dqf")))
        h = float(tf) - float(t0)
        if not h > 0.0:
            raise ValueError(f"a cubic through two points needs tf > t0, got t0={t0!r}, tf={tf!r}")
        dq = qf - q0
        a2 = 3.0 / h**2 * dq - 2.0 / h * dq0 - 1.0 / h * dqf
        a3 = -2.0 / h**3 * dq + 1.0 / h**2 * (dq0 + dqf)
        return cls(q0, dq0, a2, a3, t0, tf)

    @property
    def coefficients(self) -> np.ndarray:
        """(4, 3): rows a0..a3, columns joints."""
        return np.stack([self.a0, self.a1, self.a2, self.a3])

    @property
    def duration(self) -> float:
        return self.tf - self.t0


def _basis(tau: float) -> np.ndarray:
    """(3, 4) rows of tau's powers giving (q, dq, ddq) when multiplied by the (4, 3) coefficients
    (one flat array and a matrix product: the cheapest scalar evaluation in numpy)."""
    tau2 = tau * tau
    b = np.array((1.0, tau, tau2, tau2 * tau, 0.0, 1.0, 2.0 * tau, 3.0 * tau2, 0.0, 0.0, 2.0, 6.0 * tau))
    b.shape = (3, 4)
    return b


@dataclass(frozen=True, eq=False)
class JointSpline(SplitSampling):
    """Contiguous cubic segments from t = 0 to ``duration`` (a joint-space trajectory)."""

    segments: tuple[CubicSegment, ...]
    space: ClassVar[Space] = "joint"
    duration: float = field(init=False)
    _starts: tuple[float, ...] = field(init=False, repr=False)
    _coeffs: np.ndarray = field(init=False, repr=False)  # (segments, 4, 3), for array times
    _segment_coeffs: tuple[np.ndarray, ...] = field(init=False, repr=False)  # the same, per segment

    def __post_init__(self) -> None:
        segments = tuple(self.segments)
        if not segments or not all(isinstance(s, CubicSegment) for s in segments):
            raise ValueError(f"segments must be a non-empty sequence of CubicSegment, got {self.segments!r}")
        if abs(segments[0].t0) > _TIME_EPS:
            raise ValueError(f"the first segment must start at t0 = 0, got {segments[0].t0!r}")
        for k, (prev, nxt) in enumerate(itertools.pairwise(segments)):
            if abs(nxt.t0 - prev.tf) > _TIME_EPS:
                raise ValueError(f"segment {k + 1} starts at {nxt.t0!r} but segment {k} ends at {prev.tf!r}")
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "duration", segments[-1].tf)
        object.__setattr__(self, "_starts", tuple(s.t0 for s in segments))
        coeffs = np.stack([s.coefficients for s in segments])
        coeffs.setflags(write=False)
        object.__setattr__(self, "_coeffs", coeffs)
        object.__setattr__(self, "_segment_coeffs", tuple(coeffs))

    def _index(self, t: float) -> int:
        return max(bisect.bisect_right(self._starts, t) - 1, 0)

    def _sample_scalar(self, t: float) -> Samples:
        tc = 0.0 if t < 0.0 else (self.duration if t > self.duration else t)
        k = self._index(tc)
        out = np.dot(_basis(tc - self._starts[k]), self._segment_coeffs[k])
        if tc != t:  # outside [0, duration]: hold the end point at rest
            out[1:] = 0.0
        return out[0], out[1], out[2]

    def _sample_array(self, t: np.ndarray) -> Samples:
        tc = np.clip(t, 0.0, self.duration)
        k = np.clip(np.searchsorted(self._starts, tc, side="right") - 1, 0, len(self.segments) - 1)
        tau = tc - np.asarray(self._starts)[k]
        c = self._coeffs[k]  # (n, 4, 3)
        tau_c = tau[:, None]
        p = c[:, 0] + tau_c * (c[:, 1] + tau_c * (c[:, 2] + tau_c * c[:, 3]))
        dp = c[:, 1] + tau_c * (2.0 * c[:, 2] + 3.0 * tau_c * c[:, 3])
        ddp = 2.0 * c[:, 2] + 6.0 * tau_c * c[:, 3]
        hold_outside(t, self.duration, dp, ddp)
        return p, dp, ddp


def via_point_velocities(points: np.ndarray, times: np.ndarray) -> np.ndarray:
    """B1's heuristic: zero at both ends; at a via point, zero for a joint whose direction changes
    or whose adjacent segment is flat, else the mean of the two adjacent slopes."""
    slopes = np.diff(points, axis=0) / np.diff(times)[:, None]
    velocities = np.zeros_like(points)
    before, after = slopes[:-1], slopes[1:]
    same_direction = np.sign(before) * np.sign(after) > 0.0  # False when flat or reversing
    velocities[1:-1] = np.where(same_direction, 0.5 * (before + after), 0.0)
    return velocities


def via_point_spline(
    points: Sequence[Sequence[float]] | np.ndarray, times: Sequence[float] | np.ndarray
) -> JointSpline:
    """The B1 construction: a cubic per interval through ``points`` (n, 3) [rad] at ``times`` (n,) [s],
    times starting at 0 and strictly increasing, with the via-point velocity heuristic
    (``via_point_velocities``) and zero velocity at both ends."""
    pts = check_real_array("points", points)
    ts = check_real_array("times", times)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 2 or not np.all(np.isfinite(pts)):
        raise ValueError(f"points must be a finite (n, 3) array with n >= 2 [rad], got shape {pts.shape}")
    if ts.shape != (pts.shape[0],) or not np.all(np.isfinite(ts)):
        raise ValueError(f"times must be {pts.shape[0]} finite numbers (one per point) [s], got {times!r}")
    if ts[0] != 0.0 or np.any(np.diff(ts) <= 0.0):
        raise ValueError(f"times must start at 0 and increase strictly [s], got {ts.tolist()}")
    vel = via_point_velocities(pts, ts)
    return JointSpline(
        tuple(
            CubicSegment.from_boundary(pts[k], pts[k + 1], vel[k], vel[k + 1], ts[k], ts[k + 1])
            for k in range(len(ts) - 1)
        )
    )


def _limits(value: object, default: tuple[float, float, float], name: str, unit: str) -> np.ndarray:
    arr = check_real_array(name, default if value is None else value)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ValueError(f"{name} must be 3 finite numbers > 0 [{unit}], got {value!r}")
    return arr


def min_duration(delta: np.ndarray, dq_max: np.ndarray, ddq_max: np.ndarray) -> float:
    """Shortest T of rest-to-rest cubics moving each joint by ``delta`` within the limits: a cubic's
    peak speed is 1.5 |delta| / T (mid-way), its peak acceleration 6 |delta| / T^2 (at the ends)."""
    d = np.abs(delta)
    return float(np.max(np.maximum(1.5 * d / dq_max, np.sqrt(6.0 * d / ddq_max))))


def min_duration_spline(
    q0: ArrayLike, qf: ArrayLike, dq_max: ArrayLike | None = None, ddq_max: ArrayLike | None = None
) -> JointSpline:
    """B2: one rest-to-rest cubic per joint from ``q0`` to ``qf`` [rad], all joints arriving together
    after the shortest common duration with |dq_i| <= dq_max_i [rad/s] and |ddq_i| <= ddq_max_i
    [rad/s^2] (defaults ``DEFAULT_DQ_MAX``, ``DEFAULT_DDQ_MAX``). q0 == qf gives a hold of duration 0."""
    start, goal = _vec3(q0, "q0"), _vec3(qf, "qf")
    vmax = _limits(dq_max, DEFAULT_DQ_MAX, "dq_max", "rad/s")
    amax = _limits(ddq_max, DEFAULT_DDQ_MAX, "ddq_max", "rad/s^2")
    duration = min_duration(goal - start, vmax, amax)
    zero = np.zeros(3)
    if duration == 0.0:
        return JointSpline((CubicSegment(goal, zero, zero, zero, 0.0, 0.0),))
    return JointSpline((CubicSegment.from_boundary(start, goal, zero, zero, 0.0, duration),))


def lab_via_point_spline() -> JointSpline:
    """B1: q_a, q_b, q_c at 0, 2.5 and 5 s."""
    return via_point_spline(B1_POINTS, B1_TIMES)


def approach_move(dq_max: ArrayLike | None = None, ddq_max: ArrayLike | None = None) -> JointSpline:
    """B2c: from q = 0 to the approach configuration (0.096, 0.967, -1.061) rad."""
    return min_duration_spline((0.0, 0.0, 0.0), APPROACH_CONFIGURATION, dq_max, ddq_max)
