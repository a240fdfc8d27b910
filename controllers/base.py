"""The interface every controller follows, and the helpers they share.

A controller maps a batch of plain states (t [s], q [rad], dq [rad/s]) of N envs to joint torques
[Nm], clipped to the actuator limits; ``saturated`` says which joints the unclipped law wanted
beyond its limit. One env is the batch of one: (3,) q and dq give (3,) torques.
Trajectories follow ``puma_env.trajectories.base.Trajectory``: outside [0, duration] they hold
their start or end point at rest, so a controller that keeps running after the end holds the goal.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from puma_env.trajectories.base import Space, Trajectory, check_trajectory_protocol
from puma_env.validation import check_number, env_suffix


@runtime_checkable
class TorqueController(Protocol):
    """``reset(trajectories)`` once per episode (``env_ids`` for some envs of the batch), then
    ``tau = ctrl(t, q, dq)`` every control step. A controller may take a tracker's measurement of
    the tip too, as the optional keywords ``tip_pose`` and ``tip_velocity`` ((N, 3) each, x, y,
    alpha and their rates): ``puma-eval`` passes them with ``sensors="encoders+tracker"`` to the
    controllers whose call has them."""

    @property
    def saturated(self) -> np.ndarray:
        """bool (N, 3) (or (3,)) of the last call: where |unclipped torque| exceeded the limit."""
        ...

    def reset(
        self, trajectories: Trajectory | Sequence[Trajectory], env_ids: Sequence[int] | np.ndarray | None = None
    ) -> None:
        """(Re)start the batch on ``trajectories``, one per env (a single one is a batch of one), at
        the start of an episode; with ``env_ids``, restart only those envs, ``trajectories[k]`` (or
        the single one) being env ``env_ids[k]``'s. The batch size N is the number of trajectories
        of the call without ``env_ids``."""
        ...

    def __call__(self, t: float | np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Joint torques [Nm], shape (N, 3) (or (3,) for a batch of one), clipped to the actuator
        limits, at times ``t`` [s] (a float, or shape (N,)) and states ``q`` [rad] and ``dq``
        [rad/s] of shape (N, 3) (or (3,)). Call ``reset`` first."""
        ...


def _real_array(value: object) -> np.ndarray | None:
    """``value`` as a float array, or None when it is not booleans, integers or floats (a string, a
    complex number whose imaginary part a cast would drop, an object)."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):  # a ragged nesting
        return None
    return arr.astype(float, copy=False) if arr.dtype.kind in "biuf" else None


def torques_to_action(tau: np.ndarray, torque_limits: np.ndarray) -> np.ndarray:
    """Joint torques [Nm], shape (..., 3) -> the env's normalized action tau / limit, float32,
    clipped to [-1, 1]."""
    torques, limits = _real_array(tau), _real_array(torque_limits)
    if torques is None or torques.ndim == 0 or torques.shape[-1] != 3 or not np.isfinite(torques).all():
        raise ValueError(f"tau must be 3 finite torques [Nm], got {tau if torques is None else torques!r}")
    if limits is None or limits.shape != (3,) or not np.isfinite(limits).all() or (limits <= 0).any():
        shown = torque_limits if limits is None else limits
        raise ValueError(f"torque_limits must be 3 finite limits > 0 [Nm], got {shown!r}")
    return (torques / limits).clip(-1.0, 1.0).astype(np.float32)


def check_trajectory(trajectory: Trajectory, spaces: tuple[Space, ...], owner: str) -> float:
    """Check that ``trajectory`` looks like a ``Trajectory`` in one of ``spaces``; its duration [s]."""
    check_trajectory_protocol(trajectory, spaces, owner)
    return check_number("trajectory duration", trajectory.duration, 0.0, unit="s")


def raise_non_finite(
    t: np.ndarray, q: np.ndarray, dq: np.ndarray, env: int, single: bool, raw: np.ndarray | None = None
) -> None:
    """Name the non-finite input of env ``env`` (or, with finite inputs, its non-finite torques)."""
    where = env_suffix(env, single)
    for name, value, unit in (("t", t, "s"), ("q", q, "rad"), ("dq", dq, "rad/s")):
        if not np.all(np.isfinite(value[env])):
            shown = float(value[env]) if name == "t" else value[env]
            raise ValueError(f"{name} must be finite [{unit}]{where}, got {shown!r}")
    shown_raw = None if raw is None else raw[env]
    raise ValueError(
        f"the control law gave non-finite torques {shown_raw!r}{where} at t={t[env]}, q={q[env]!r}, dq={dq[env]!r}"
    )


def clip_torques(raw: np.ndarray, limits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The torques clipped to +-limits [Nm], and where the unclipped torque exceeded them."""
    return raw.clip(-limits, limits), np.abs(raw) > limits
