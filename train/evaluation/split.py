"""Several controllers over one batch of envs: ``SplitController``.

``puma-eval`` steps every analytic controller (and every controller of the user's) in one vector
env, each on its own copy of the run's episodes, and the kp sweep steps its gains side by side: one
call of the env and of the physics per step for all of them, each controller called on its rows.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from puma_env.sensing import takes_tip


class SplitController:
    """Several batched controllers over one batch: ``parts[k]`` drives the envs ``env_ids[k]``
    (each env in exactly one part), so runs with different controllers step as one batch."""

    def __init__(self, parts: Sequence[Any], env_ids: Sequence[Sequence[int]]) -> None:
        self.parts = list(parts)
        self.env_ids = [np.asarray(ids, dtype=np.intp) for ids in env_ids]
        everyone = np.sort(np.concatenate(self.env_ids))
        if not np.array_equal(everyone, np.arange(everyone.size)):
            raise ValueError(f"each env must be in exactly one part, got {[ids.tolist() for ids in self.env_ids]}")
        self.num_envs = everyone.size
        self._takes_tip = [takes_tip(part) for part in self.parts]
        self.fallback = np.zeros(self.num_envs, dtype=bool)  # a part's solver fell back (``MPCController``)

    def reset(self, trajectories: Sequence[Any], env_ids: Any = None) -> None:
        if env_ids is None:
            for part, ids in zip(self.parts, self.env_ids, strict=True):
                part.reset([trajectories[i] for i in ids.tolist()])
            return
        given = dict(zip(np.asarray(env_ids).tolist(), trajectories, strict=True))
        for part, ids in zip(self.parts, self.env_ids, strict=True):
            local = [k for k, i in enumerate(ids.tolist()) if i in given]
            if local:
                part.reset([given[int(ids[k])] for k in local], np.array(local))

    def __call__(self, t: np.ndarray, q: np.ndarray, dq: np.ndarray, **tip: np.ndarray) -> np.ndarray:
        """Each part on its rows; ``tip`` (a tracker's ``tip_pose``, ``tip_velocity``) goes to the
        parts whose call takes it."""
        tau = np.zeros((self.num_envs, 3))
        for part, ids, handed in zip(self.parts, self.env_ids, self._takes_tip, strict=True):
            rows = {key: value[ids] for key, value in tip.items()} if handed else {}
            tau[ids] = part(t[ids], q[ids], dq[ids], **rows)
            fallback = getattr(part, "fallback", None)  # only a controller that solves has it
            self.fallback[ids] = False if fallback is None else fallback
        return tau
