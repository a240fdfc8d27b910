"""What every trajectory is: a duration, a space, and ``sample(t) -> (p, dp, ddp)``.

Time convention shared by all trajectories: t runs over [0, duration]; before 0 a trajectory holds
its start point, after ``duration`` its end point, both with zero velocity and acceleration (so a
controller that keeps running after the end sees a fixed set point, and one that starts early
sees the robot's start). Inside the interval the values are the trajectory's own, even at t = 0
where some of them (the C1 circle) already move.

``sample`` takes a scalar (returns three arrays of shape (3,)) or an array of times (returns
three arrays of shape (len(t), 3)). The env samples a whole episode in one array call when it
plans it; the scalar path is the per-step one: the controllers call it once per control step
when their envs track one path at one time (a single env included, ``controllers/common.py``),
and rendering once per frame. So each class implements it with ``math`` on floats and builds one
small array.
"""

from __future__ import annotations

import math
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from puma_env.validation import check_number, check_real_array, number_rule

# [s] the longest trajectory the env takes: an episode's desired states are tabulated at every
# control step ((K + 2) x 9 floats), 0.26 GB for an hour of 1 ms steps (frame_skip=1), 26 MB at the
# default 10 ms; a duration of 1e9 s asked for 745 GiB. The sampler draws 5-20 s, the longest preset
# (word) lasts 26.3 s. ``check_feasible`` and ``trajectory_from_config`` hold every trajectory to it
# before sampling one (a circle of 1e9 turns asked ``check_feasible`` for 3.6 TiB of sample times).
MAX_DURATION = 3600.0
_ROUNDED_MAX = MAX_DURATION * (1.0 + 1e-12)
_DURATION_WHY = (
    "the longest episode the env tabulates (an hour of 1 ms control steps: 3.6 million desired states, 0.26 GB)"
)

Space = Literal["joint", "task"]
"""A trajectory's space: "joint" (q1, q2, q3) [rad] or "task" (x, y, alpha) [m, m, rad]."""
Samples = tuple[np.ndarray, np.ndarray, np.ndarray]
"""``sample(t)``'s (p, dp, ddp): position, velocity, acceleration; each (3,) for a scalar t, (len(t), 3) else."""


@runtime_checkable
class Trajectory(Protocol):
    """A joint-space (q1, q2, q3) [rad] or task-space (x, y, alpha) [m, m, rad] trajectory."""

    @property
    def duration(self) -> float:
        """Length of the trajectory [s], >= 0; it runs over t in [0, duration]."""
        ...

    @property
    def space(self) -> Space:
        """``"joint"``: samples are q (q1, q2, q3) [rad]; ``"task"``: the tip's (x, y, alpha) [m, m, rad]."""
        ...

    def sample(self, t: float | np.ndarray) -> Samples:
        """Position, velocity and acceleration ``(p, dp, ddp)`` at time(s) ``t`` [s] (per second and per
        second squared of p's units): each of shape (3,) for a scalar t, (len(t), 3) for an array of
        times. Outside [0, duration] the start or end point at rest (dp = ddp = 0)."""
        ...


def check_trajectory_protocol(trajectory: Any, spaces: tuple[str, ...], owner: str) -> None:
    """``ValueError`` unless ``trajectory`` has a ``Trajectory``'s duration, space and sample and
    its space is one of ``spaces``; ``owner`` (what takes it) names the rule broken."""
    for attribute in ("duration", "space", "sample"):
        if not hasattr(trajectory, attribute):
            raise ValueError(
                f"{owner} needs a trajectory with duration, space and sample(t); "
                f"{type(trajectory).__name__} has no {attribute!r}"
            )
    if trajectory.space not in spaces:
        raise ValueError(f"{owner} tracks {' or '.join(spaces)}-space trajectories, got space={trajectory.space!r}")


def duration_rule(strict: bool = True) -> str:
    """What a trajectory's duration must be, as the messages say it: in (0, ``MAX_DURATION``] [s] for
    the env (``strict``), in [0, ``MAX_DURATION``] for ``check_feasible`` (a hold of duration 0 is one
    sample)."""
    return f"{number_rule(0.0, strict=strict, unit='s', maximum=MAX_DURATION)}, {_DURATION_WHY}"


def check_duration(trajectory: Any, strict: bool = True) -> float:
    """``trajectory.duration`` as a float when it follows ``duration_rule(strict)``, else a ValueError
    naming it, before anything samples the trajectory over it."""
    try:  # a path drawn at the bound may come out a rounding above it (3600.0000000000005)
        return check_number("trajectory.duration", trajectory.duration, 0.0, strict=strict, maximum=_ROUNDED_MAX)
    except ValueError:
        raise ValueError(f"trajectory.duration must be {duration_rule(strict)}, got {trajectory.duration!r}") from None


def check_finite_samples(samples: Samples, times: np.ndarray) -> None:
    """Raise ValueError naming the first non-finite sample of ``sample(times)`` (p, dp or ddp, its
    values and time): a NaN read as a pose puts it out of reach, "the wrist centre nan m" away."""
    for name, values in zip(("p", "dp", "ddp"), samples, strict=True):
        bad = ~np.isfinite(values).all(axis=1)
        if bad.any():
            k = int(np.argmax(bad))
            raise ValueError(
                f"trajectory.sample(t) must be finite, got {name}={values[k].tolist()} at t={times[k]:g} s"
            )


def scalar_time(t: float | np.ndarray) -> float | None:
    """t as a float when it is a scalar (None for an array); raises on a non-finite time."""
    if isinstance(t, (float, int)):  # a tuple: faster than a union here
        value = float(t)
    else:
        arr = check_real_array("time t", t)
        if arr.ndim != 0:
            return None
        value = float(arr)
    if not math.isfinite(value):
        raise ValueError(f"time t must be finite, got {value!r}")
    return value


def time_array(t: float | np.ndarray) -> np.ndarray:
    """A 1-d float array of times; raises on non-finite entries or more than one dimension."""
    arr = check_real_array("time t", t)
    if arr.ndim != 1:
        raise ValueError(f"times must be a scalar or a 1-d array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"times must be finite, got {arr[~np.isfinite(arr)][:3].tolist()} among them")
    return arr


class SplitSampling:
    """``sample(t)`` for trajectories with a scalar fast path ``_sample_scalar(t: float)`` and a
    vectorized ``_sample_array(t: ndarray)``: picks one by the type of t."""

    def sample(self, t: float | np.ndarray) -> Samples:
        ts = scalar_time(t)
        if ts is not None:
            return self._sample_scalar(ts)  # type: ignore[attr-defined]
        return self._sample_array(time_array(t))  # type: ignore[attr-defined]


def hold_outside(t: np.ndarray, duration: float, dp: np.ndarray, ddp: np.ndarray) -> None:
    """Zero the velocity and acceleration rows of samples taken outside [0, duration], in place
    (their positions come from the clamped time, i.e. the start or the end point)."""
    outside = (t < 0.0) | (t > duration)
    if np.any(outside):
        dp[outside] = 0.0
        ddp[outside] = 0.0


def as_point(value: object, size: int, name: str) -> tuple[float, ...]:
    """A finite point of ``size`` coordinates as a tuple of floats (hashable, comparable)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):  # a string in it, or a ragged nesting: numpy's words name neither
        arr = np.full(0, np.nan)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be {size} finite numbers, got {value!r}")
    return tuple(float(v) for v in arr)


def as_positive(value: object, name: str, unit: str) -> float:
    """A finite number > 0 as a float."""
    return check_number(name, value, 0.0, strict=True, unit=unit)


def as_finite(value: object, name: str, unit: str) -> float:
    """A finite number as a float."""
    return check_number(name, value, unit=unit)
