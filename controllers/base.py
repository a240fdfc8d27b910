"""The interface every controller follows, and the helpers they share.

A controller maps a plain state (t [s], q [rad], dq [rad/s]) to joint torques [Nm], clipped to the
actuator limits; ``saturated`` says which joints the unclipped law wanted beyond its limit.
Trajectories follow ``puma_env.trajectories.base.Trajectory``: outside [0, duration] they hold
their start or end point at rest, so a controller that keeps running after the end holds the goal.
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np

from puma_env.trajectories.base import Space, Trajectory


@runtime_checkable
class TorqueController(Protocol):
    """``reset(trajectory)`` once per episode, then ``tau = ctrl(t, q, dq)`` every control step."""

    @property
    def saturated(self) -> np.ndarray:
        """bool[3] of the last call: where |unclipped torque| exceeded the limit."""
        ...

    def reset(self, trajectory: Trajectory) -> None: ...

    def __call__(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray: ...


def torques_to_action(tau: np.ndarray, torque_limits: np.ndarray) -> np.ndarray:
    """Joint torques [Nm] -> the env's normalized action tau / limit, float32, clipped to [-1, 1]."""
    tau = np.asarray(tau, dtype=float)
    limits = np.asarray(torque_limits, dtype=float)
    t = tau.tolist() if tau.shape == (3,) else None
    if t is None or not (math.isfinite(t[0]) and math.isfinite(t[1]) and math.isfinite(t[2])):
        raise ValueError(f"tau must be 3 finite torques [Nm], got {tau!r}")
    lim = limits.tolist() if limits.shape == (3,) else None
    if lim is None or not all(math.isfinite(v) and v > 0 for v in lim):
        raise ValueError(f"torque_limits must be 3 finite limits > 0 [Nm], got {limits!r}")
    # Python floats: the same IEEE division and clip as numpy's, at a tenth of the per-call cost
    # (numpy's overhead on 3-vectors was a fifth of the closed loop's time, benchmarks/RESULTS.md).
    r0, r1, r2 = t[0] / lim[0], t[1] / lim[1], t[2] / lim[2]
    return np.array((min(1.0, max(-1.0, r0)), min(1.0, max(-1.0, r1)), min(1.0, max(-1.0, r2))), dtype=np.float32)


def check_trajectory(trajectory: Trajectory, spaces: tuple[Space, ...], owner: str) -> float:
    """Check that ``trajectory`` looks like a ``Trajectory`` in one of ``spaces``; its duration [s]."""
    for attribute in ("duration", "space", "sample"):
        if not hasattr(trajectory, attribute):
            raise ValueError(
                f"{owner}.reset needs a trajectory with duration, space and sample(t); "
                f"{type(trajectory).__name__} has no {attribute!r}"
            )
    if trajectory.space not in spaces:
        raise ValueError(f"{owner} tracks {' or '.join(spaces)}-space trajectories, got space={trajectory.space!r}")
    duration = float(trajectory.duration)
    if not math.isfinite(duration) or duration < 0.0:
        raise ValueError(f"trajectory duration must be a finite number >= 0 [s], got {duration!r}")
    return duration


def as_state(t: float, q: np.ndarray, dq: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The per-call shape check. Finiteness is checked once on the resulting torque (non-finite
    inputs propagate into it), and only then are the inputs searched for the culprit."""
    q = np.asarray(q, dtype=float)
    dq = np.asarray(dq, dtype=float)
    if q.shape != (3,):
        raise ValueError(f"q must have shape (3,) [rad], got shape {q.shape}")
    if dq.shape != (3,):
        raise ValueError(f"dq must have shape (3,) [rad/s], got shape {dq.shape}")
    return float(t), q, dq


def raise_non_finite(t: float, q: np.ndarray, dq: np.ndarray, raw_tau: tuple[float, ...]) -> None:
    """Name the non-finite input behind a non-finite torque (called only on that error path)."""
    if not math.isfinite(t):
        raise ValueError(f"t must be finite [s], got {t!r}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"q must be finite [rad], got {q!r}")
    if not np.all(np.isfinite(dq)):
        raise ValueError(f"dq must be finite [rad/s], got {dq!r}")
    raise ValueError(f"the control law gave non-finite torques {raw_tau!r} at t={t}, q={q!r}, dq={dq!r}")


class TorqueClip:
    """Clip to +-limits [Nm] and record where the unclipped torque exceeded them."""

    def __init__(self, torque_limits: np.ndarray) -> None:
        limits = np.asarray(torque_limits, dtype=float)
        if limits.shape != (3,) or not np.all(np.isfinite(limits)) or np.any(limits <= 0):
            raise ValueError(f"torque limits must be 3 finite values > 0 [Nm], got {limits!r}")
        self.limits = limits.copy()
        self._limits = tuple(float(v) for v in limits)
        self.saturated = np.zeros(3, dtype=bool)

    def __call__(self, t: float, q: np.ndarray, dq: np.ndarray, raw0: float, raw1: float, raw2: float) -> np.ndarray:
        """The clipped torque array for unclipped torques raw0..raw2 [Nm] computed at (t, q, dq)."""
        if not math.isfinite(raw0 + raw1 + raw2):
            raise_non_finite(t, q, dq, (raw0, raw1, raw2))
        l0, l1, l2 = self._limits
        # Python floats: three scalar clips cost a fraction of one numpy call on a 3-vector.
        self.saturated = np.array((abs(raw0) > l0, abs(raw1) > l1, abs(raw2) > l2))
        return np.array(
            (
                l0 if raw0 > l0 else -l0 if raw0 < -l0 else raw0,
                l1 if raw1 > l1 else -l1 if raw1 < -l1 else raw1,
                l2 if raw2 > l2 else -l2 if raw2 < -l2 else raw2,
            )
        )
