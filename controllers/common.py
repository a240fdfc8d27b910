"""What every controller here shares: its own nominal model, the trajectories of a batch of envs,
the call's shape checks, the torque clip and the saturation flags of the last call."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Hashable, Sequence
from typing import Any

import numpy as np

from controllers.base import Space, Trajectory, check_trajectory, clip_torques, raise_non_finite
from controllers.nominal import NominalModel
from puma_env.trajectories.base import Samples
from puma_env.trajectories.feasibility import joint_range_problem
from puma_env.trajectories.tabulated import TabulatedTrajectory
from puma_env.validation import check_real_array, env_suffix


def _key(trajectory: Trajectory) -> Hashable:
    """Equal frozen trajectories share a key (so they are sampled once); others go by identity."""
    try:
        hash(trajectory)
    except TypeError:
        return ("id", id(trajectory))
    return trajectory


class TrajectoryBatch:
    """The trajectories of N envs. ``track`` maps a given trajectory to the one a controller
    follows (the identity, or a joint spline of a task path); envs whose trajectories are equal
    share one tracked trajectory, built once and sampled in one call per control step."""

    def __init__(self, given: Sequence[Trajectory], track: Callable[[Trajectory], Trajectory]) -> None:
        self._track = track
        self.given: list[Trajectory] = list(given)
        self.tracked: list[Trajectory] = [None] * len(given)  # type: ignore[list-item]
        self.replace(np.arange(len(given)), given)

    def replace(self, env_ids: np.ndarray, given: Sequence[Trajectory]) -> None:
        known = {_key(g): tracked for g, tracked in zip(self.given, self.tracked, strict=True) if tracked is not None}
        for env, trajectory in zip(env_ids.tolist(), given, strict=True):
            key = _key(trajectory)
            if key not in known:
                tracked = self._track(trajectory)
                if isinstance(trajectory, TabulatedTrajectory) and not isinstance(tracked, TabulatedTrajectory):
                    tracked = TabulatedTrajectory(tracked, trajectory.times)  # followed at the same instants
                known[key] = tracked
            self.given[env], self.tracked[env] = trajectory, known[key]
        groups: dict[int, tuple[Trajectory, list[int]]] = {}
        for env, tracked in enumerate(self.tracked):
            groups.setdefault(id(tracked), (tracked, []))[1].append(env)
        self._groups = [(tracked, np.array(envs)) for tracked, envs in groups.values()]
        self._tables = self._stack_tables()

    def _stack_tables(self) -> tuple[list[dict[float, int]], np.ndarray] | None:
        """When every tracked path is a ``TabulatedTrajectory``: each env's instants and the tables
        stacked (3, N, K, 3), padded with their last row, so a step at tabulated instants is one
        gather for the whole batch (else None)."""
        if not all(isinstance(tracked, TabulatedTrajectory) for tracked in self.tracked):
            return None
        tables = [tracked.table for tracked in self.tracked]  # type: ignore[attr-defined]
        length = max(table[0].shape[0] for table in tables)
        stacked = np.empty((3, len(tables), length, 3))
        for env, table in enumerate(tables):
            for k in range(3):
                stacked[k, env, : table[k].shape[0]] = table[k]
                stacked[k, env, table[k].shape[0] :] = table[k][-1]
        return [tracked.index for tracked in self.tracked], stacked  # type: ignore[attr-defined]

    def sample(self, t: np.ndarray) -> Samples:
        """Desired (p, dp, ddp), each (N, 3), at each env's time t (N,) [s]."""
        if self._tables is not None:
            indices, stacked = self._tables
            rows = [index.get(time) for index, time in zip(indices, t.tolist(), strict=True)]
            if None not in rows:
                gathered = stacked[:, np.arange(len(rows)), rows]
                return gathered[0], gathered[1], gathered[2]
        if len(self._groups) == 1 and (t == t[0]).all():  # the common case: one path, one time
            p, dp, ddp = (np.asarray(v, dtype=float)[None] for v in self._groups[0][0].sample(float(t[0])))
            return p.repeat(len(t), axis=0), dp.repeat(len(t), axis=0), ddp.repeat(len(t), axis=0)
        out = np.empty((3, len(t), 3))
        for tracked, envs in self._groups:
            times = t[envs]
            samples = tracked.sample(float(times[0])) if np.all(times == times[0]) else tracked.sample(times)
            for k in range(3):
                out[k, envs] = samples[k]
        return out[0], out[1], out[2]


def _env_ids(env_ids: Sequence[int] | np.ndarray, size: int, owner: str) -> np.ndarray:
    ids = np.asarray(env_ids)
    if ids.shape == (0,):  # no env to restart (a vector env's step where none ended)
        return ids.astype(np.intp)
    if ids.ndim != 1 or not np.issubdtype(ids.dtype, np.integer) or np.any((ids < 0) | (ids >= size)):
        raise ValueError(f"{owner}.reset: env_ids must be a 1-d sequence of ints in [0, {size}), got {env_ids!r}")
    if len(np.unique(ids)) != len(ids):
        raise ValueError(f"{owner}.reset: env_ids must not repeat, got {env_ids!r}")
    return ids


def measured_tip(
    pose: np.ndarray | None, velocity: np.ndarray | None, shape: tuple[int, ...], owner: str
) -> tuple[np.ndarray, np.ndarray] | None:
    """A tracker's (pose, velocity) as finite (N, 3) arrays, or None when not given."""
    if pose is None and velocity is None:
        return None
    if pose is None or velocity is None:
        raise ValueError(f"{owner}: pass tip_pose and tip_velocity together, got only one of them")
    out = []
    for name, value in (("tip_pose", pose), ("tip_velocity", velocity)):
        arr = np.asarray(value)
        fits = arr.shape == shape or (shape[0] == 1 and arr.shape == (3,))  # one env: (3,) too
        if not fits or arr.dtype.kind not in "biuf" or not np.isfinite(arr).all():
            raise ValueError(f"{owner}: {name} must be finite with q's shape {shape}, got {value!r}")
        out.append(arr.astype(float, copy=False).reshape(shape))
    return out[0], out[1]


CHECK_DT = 0.01  # s: the grid a path is checked on at reset (the env's control period)


def check_joint_ranges(times: np.ndarray, q: np.ndarray, ranges: np.ndarray, elbow: str) -> None:
    """``ValueError`` when the joint path ``q`` (n, 3) [rad], sampled on the evenly spaced grid
    ``times`` [s], leaves a joint's range (``ranges`` (3, 2) [rad]), in ``check_feasible``'s words:
    the arm cannot follow it there on the ``elbow`` branch."""
    dt = float(times[1] - times[0]) if times.size > 1 else CHECK_DT
    problem = joint_range_problem(q, ranges, times, dt)
    if problem is not None:
        raise ValueError(f"the path on the elbow-{elbow} branch: {problem}")


def turned_into_ranges(q: np.ndarray, middles: np.ndarray) -> np.ndarray:
    """``q`` [rad] moved by whole turns, per joint, to the angle nearest each range's middle
    (``middles`` (3,) [rad]): within the range when any turn of it is, for a range narrower than a turn."""
    return q + (2.0 * np.pi) * np.round((middles - q) / (2.0 * np.pi))


class NominalModelController:
    """Base of the analytic controllers over a batch of N envs: ``config`` of type ``config_type``
    (with ``kp``, ``kv``), dynamics from ``nominal`` (None builds ``NominalModel()``, the nominal
    parameters). Subclasses give ``_law(t, q, dq, desired)`` -> unclipped torques (N, 3)."""

    spaces: tuple[Space, ...] = ("task",)

    def __init__(self, config: Any, config_type: type, nominal: NominalModel | None) -> None:
        if type(config) is not config_type:  # a sibling's (a subclass) would have its settings ignored
            raise ValueError(f"config must be a {config_type.__name__}, got {type(config).__name__}")
        if nominal is not None and not isinstance(nominal, NominalModel):
            raise ValueError(f"nominal must be a NominalModel or None, got {nominal!r}")
        self.config = config
        self.nominal = NominalModel() if nominal is None else nominal
        self.torque_limits = self.nominal.torque_limits.copy()
        self.kp = np.array(config.kp)
        self.kv = np.array(config.kv)
        self._batch: TrajectoryBatch | None = None
        self._tip: tuple[np.ndarray, np.ndarray] | None = None  # the call's measured tip (pose, velocity)
        self._saturated = np.zeros((1, 3), dtype=bool)
        self._single = True

    def set_env_gains(self, kp: Sequence[Sequence[float]], kv: Sequence[Sequence[float]]) -> None:
        """Each env its own gains, e.g. a gain sweep in one batch: ``kp`` and ``kv`` hold one row of
        three gains per env, in the config's units, each row checked as the config checks its own;
        the calls must then be on a batch of that many envs."""
        try:
            rows_kp, rows_kv = [list(row) for row in kp], [list(row) for row in kv]
        except TypeError:
            raise ValueError(f"kp and kv must hold one row of 3 gains per env, got kp={kp!r}, kv={kv!r}") from None
        if len(rows_kp) != len(rows_kv) or not rows_kp:
            raise ValueError(f"kp and kv need one row per env, got {len(rows_kp)} and {len(rows_kv)} rows")
        checked = [dataclasses.replace(self.config, kp=a, kv=b) for a, b in zip(rows_kp, rows_kv, strict=True)]
        self.kp = np.array([c.kp for c in checked])
        self.kv = np.array([c.kv for c in checked])

    # --- the batch ---

    @property
    def num_envs(self) -> int:
        """N of the last ``reset`` (0 before the first)."""
        return 0 if self._batch is None else len(self._batch.given)

    @property
    def trajectories(self) -> tuple[Trajectory, ...]:
        """The trajectories ``reset`` was given, one per env."""
        return () if self._batch is None else tuple(self._batch.given)

    @property
    def trajectory(self) -> Trajectory | None:
        """The trajectory of a batch of one (None before ``reset``)."""
        return None if self._batch is None else self._one(self._batch.given, "trajectories")

    def _one(self, items: list[Trajectory], batch_property: str) -> Trajectory:
        if len(items) != 1:
            raise ValueError(f"{type(self).__name__} runs {len(items)} envs; use .{batch_property}")
        return items[0]

    @property
    def saturated(self) -> np.ndarray:
        """bool (N, 3) of the last call: where the unclipped torque exceeded the limit; (3,) after a
        call on (3,) states, or after a reset with one trajectory until the next call. All False
        before the first call. A copy: a later reset of some envs leaves a logged one alone."""
        return self._saturated[0].copy() if self._single else self._saturated.copy()

    def _track(self, trajectory: Trajectory) -> Trajectory:
        """The trajectory this controller follows for a given one (itself, here)."""
        return trajectory

    def _reset_state(self, env_ids: np.ndarray) -> None:
        """Clear any internal state of ``env_ids`` (an observer's estimate); nothing here."""

    def reset(
        self, trajectories: Trajectory | Sequence[Trajectory], env_ids: Sequence[int] | np.ndarray | None = None
    ) -> None:
        """(Re)start the batch on ``trajectories`` (one per env; a single one is a batch of one), or,
        with ``env_ids``, only those envs (``trajectories[k]``, or the single one, is env_ids[k]'s)."""
        owner = type(self).__name__
        one = hasattr(trajectories, "sample") or isinstance(trajectories, (str, bytes))  # a str: check_trajectory says
        if not one and not hasattr(trajectories, "__iter__"):
            raise ValueError(f"{owner}.reset takes a trajectory or a sequence of them, got {trajectories!r}")
        given = [trajectories] if one else list(trajectories)  # type: ignore[arg-type]
        for trajectory in given:
            check_trajectory(trajectory, self.spaces, owner)
        if env_ids is None:
            if not given:
                raise ValueError(f"{owner}.reset needs at least one trajectory")
            self._batch = TrajectoryBatch(given, self._track)
            self._saturated = np.zeros((len(given), 3), dtype=bool)
            self._single = one  # the flags' shape: (3,) for one trajectory, (N, 3) for a sequence, until a call
            self._reset_state(np.arange(len(given)))
            return
        if self._batch is None:
            raise RuntimeError(f"call {owner}.reset(trajectories) without env_ids first")
        ids = _env_ids(env_ids, self.num_envs, owner)
        if one:
            given = given * len(ids)
        if len(given) != len(ids):
            raise ValueError(f"{owner}.reset: {len(given)} trajectories for {len(ids)} env_ids")
        self._batch.replace(ids, given)
        self._saturated[ids] = False
        self._reset_state(ids)

    # --- the call ---

    def _law(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, desired: Samples) -> np.ndarray:
        raise NotImplementedError

    def _commanded(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> None:
        """Called with the clipped torques a call returns (an observer integrates them)."""

    def _states(self, t: Any, q: Any, dq: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """t (N,), q and dq (N, 3), checked; remembers whether the call was on one (3,) state."""
        if self._batch is None:
            raise RuntimeError(f"call {type(self).__name__}.reset(trajectory) first")
        n = self.num_envs
        q, dq, t = check_real_array("q", q), check_real_array("dq", dq), check_real_array("t", t)
        single = q.shape == (3,) and n == 1
        shape = "(3,) or (1, 3)" if n == 1 else f"({n}, 3)"
        if n == 1 and q.shape != dq.shape and {q.shape, dq.shape} <= {(3,), (1, 3)}:
            raise ValueError(f"q and dq must have the same shape, (3,) or (1, 3), got {q.shape} and {dq.shape}")
        for name, value, unit in (("q", q, "rad"), ("dq", dq, "rad/s")):
            if value.shape != (n, 3) and not (single and value.shape == (3,)):
                raise ValueError(
                    f"{name} must have shape {shape} [{unit}]: the controller was reset for {n} "
                    f"env{'s' if n > 1 else ''}, got shape {value.shape}"
                )
        if t.shape not in ((), (n,)) and not (n == 1 and t.shape == (1,)):
            raise ValueError(f"t must be a float or an array of shape ({n},) [s], got shape {t.shape}")
        t = t.reshape(n) if t.size == n else np.full(n, t)
        q, dq = q.reshape(n, 3), dq.reshape(n, 3)
        if not (np.isfinite(t).all() and np.isfinite(q).all() and np.isfinite(dq).all()):
            finite = np.isfinite(t) & np.isfinite(q).all(axis=1) & np.isfinite(dq).all(axis=1)
            raise_non_finite(t, q, dq, int(np.argmin(finite)), single)
        self._single = single
        return t, q, dq

    def __call__(
        self,
        t: float | np.ndarray,
        q: np.ndarray,
        dq: np.ndarray,
        *,
        tip_pose: np.ndarray | None = None,
        tip_velocity: np.ndarray | None = None,
    ) -> np.ndarray:
        """Joint torques [Nm] at times t [s] and states q [rad], dq [rad/s] of shape (N, 3), or (3,)
        for a batch of one, clipped to the limits. ``tip_pose`` (x, y, alpha) [m, m, rad] and
        ``tip_velocity`` [m/s, rad/s], of q's shape, are a tracker's measurement of the tip: the
        task-space laws close their loop on it instead of their model's kinematics (both or neither)."""
        t, q, dq = self._states(t, q, dq)
        self._tip = measured_tip(tip_pose, tip_velocity, q.shape, type(self).__name__)
        if self.kp.ndim == 2 and self.kp.shape[0] != len(t):
            raise ValueError(f"set_env_gains gave gains for {self.kp.shape[0]} envs, the call has {len(t)}")
        desired = self._batch.sample(t)  # type: ignore[union-attr]
        raw = self._law(t, q, dq, desired)
        if not np.isfinite(raw).all():
            env = int(np.argmin(np.isfinite(raw).all(axis=1)))
            for what, value in zip(("pose", "velocity", "acceleration"), desired, strict=True):
                if not np.isfinite(value[env]).all():  # the trajectory's fault, not the law's
                    where = env_suffix(env, self._single)
                    raise ValueError(
                        f"the trajectory gave a non-finite desired {what} {value[env]!r}{where} at t={t[env]}"
                    )
            raise_non_finite(t, q, dq, env, self._single, raw)
        tau, self._saturated = clip_torques(raw, self.torque_limits)
        self._commanded(t, q, dq, tau)
        return tau[0] if self._single else tau


class TracksJointTrajectories(NominalModelController):
    """A controller that tracks a joint trajectory per env (its path's inverse kinematics, or the
    given joint trajectory): ``joint_trajectories``, and ``joint_trajectory`` for a batch of one."""

    @property
    def joint_trajectories(self) -> tuple[Trajectory, ...]:
        """What each env tracks (the given trajectory if joint-space)."""
        return () if self._batch is None else tuple(self._batch.tracked)

    @property
    def joint_trajectory(self) -> Trajectory | None:
        """What a batch of one tracks (None before ``reset``)."""
        return None if self._batch is None else self._one(self._batch.tracked, "joint_trajectories")
