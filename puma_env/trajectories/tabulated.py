"""A trajectory with its samples at known instants computed once: ``TabulatedTrajectory``.

A batch of controllers samples every env's path at every control step, each path on its own (paths
of different shapes cannot share a call). When the instants are known beforehand, as in a batch
evaluation (the env's control instants, ``puma_env.core.EpisodePlan.times``), one vectorized call per
path computes them all, and each step is a lookup. The samples are the trajectory's own at those
exact times (its array path, which agrees with its scalar path to rounding, about 1e-16); any other
time is sampled by the trajectory itself.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from puma_env.trajectories.base import Samples, Trajectory, time_array


class TabulatedTrajectory:
    """``trajectory`` with ``samples`` (p, dp, ddp), each (len(times), 3), at ``times`` [s]; it
    looks like the trajectory (its attributes, equality and hash) and samples like it."""

    def __init__(self, trajectory: Trajectory, times: np.ndarray, samples: Samples | None = None) -> None:
        if not hasattr(trajectory, "sample"):
            raise ValueError(f"TabulatedTrajectory tabulates a trajectory (with sample(t)), got {trajectory!r}")
        times = time_array(times)
        if samples is None:
            samples = trajectory.sample(times)
        table = tuple(np.asarray(x, dtype=float) for x in samples)
        if len(table) != 3 or any(x.shape != (times.size, 3) for x in table):
            raise ValueError(
                f"samples must be three ({times.size}, 3) arrays (p, dp, ddp), got {len(table)} of shapes "
                f"{[x.shape for x in table]}"
            )
        self.trajectory = trajectory
        self._table = table
        self._times = times
        self._index = {t: k for k, t in enumerate(times.tolist())}

    @property
    def table(self) -> Samples:
        """(p, dp, ddp) at the instants, each (len(times), 3) (read them, do not write)."""
        return self._table

    @property
    def times(self) -> np.ndarray:
        """The instants of the table [s]."""
        return self._times

    @property
    def index(self) -> dict[float, int]:
        """Instant [s] -> its row of the table."""
        return self._index

    def __getattr__(self, name: str) -> Any:  # duration, space and whatever else the path has
        if name.startswith("__") or name in ("trajectory", "_table", "_times", "_index"):
            raise AttributeError(name)
        return getattr(self.trajectory, name)

    def __eq__(self, other: object) -> bool:
        inner = other.trajectory if isinstance(other, TabulatedTrajectory) else other
        return bool(self.trajectory == inner)

    def __hash__(self) -> int:
        return hash(self.trajectory)

    def __repr__(self) -> str:
        return f"TabulatedTrajectory({self.trajectory!r}, {len(self._index)} instants)"

    def sample(self, t: float | np.ndarray) -> Samples:
        if np.ndim(t) == 0:
            k = self._index.get(float(t))
            if k is None:
                return self.trajectory.sample(t)
            p, v, a = self._table
            return p[k].copy(), v[k].copy(), a[k].copy()
        rows = [self._index.get(x) for x in np.asarray(t, dtype=float).tolist()]
        if None in rows:
            return self.trajectory.sample(t)
        index = np.array(rows, dtype=np.intp)
        p, v, a = self._table
        return p[index], v[index], a[index]
