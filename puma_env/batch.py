"""N plants stepped together: one ``mujoco.rollout`` call per control step for the whole batch.

The state of env i is row i of ``state`` (MuJoCo's ``mjSTATE_FULLPHYSICS`` vector: time, qpos,
qvel, ...). A control step holds each env's torque for ``frame_skip`` physics steps (zero-order
hold) in a persistent thread pool (``mujoco.rollout.Rollout``) with one thread per core, the batch
cut into one chunk per thread: the plants cost the same, so there is no load to balance, which
MuJoCo's default (about ten chunks per thread) is for. ``python -m benchmarks`` times both
(``ceiling_over_default_chunks``); which is faster depends on the machine (``benchmarks/RESULTS.md``).

Instability: when a physics step meets a bad qpos, qvel or qacc, MuJoCo warns, resets that env's
data (time back to 0, then one step) and the rollout repeats that state for the remaining steps
(measured: the ten output times of a diverging row read 0.001 each). So a row whose physics
time did not advance by ``frame_skip`` steps, or whose state is not finite, went unstable; it keeps
its state from before the step. (A reset in the first physics step of an episode with
``frame_skip = 1`` cannot be told by time alone; the env's reset states are finite and nearly at
rest, where bounded torques cannot make MuJoCo's step diverge.)
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import mujoco
import mujoco.rollout
import numpy as np

STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


def machine_cores() -> int:
    """The cores this process may run on (its affinity mask; all the machine's where the platform
    has none, as macOS and Windows)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def one_chunk_per_thread(num_envs: int, nthread: int) -> int:
    """The ``chunk_size`` that cuts ``num_envs`` plants into one chunk per rollout thread (the module
    doc); ``nthread`` 0 (no pool) is one chunk."""
    return -(-num_envs // max(nthread, 1))


def data_layout(model: mujoco.MjModel) -> tuple[tuple[str, int], ...]:
    """The sizes that fix a model's ``MjData`` layout: ``mujoco.rollout`` steps models together
    only when these agree (the default plant and ``pumasim`` differ in their bodies)."""
    return tuple(
        (name, value) for name in dir(model) if name.startswith("n") and type(value := getattr(model, name)) is int
    )


class PlantBatch:
    """The physics of N plants, each row its own ``MjModel`` (the same object where they agree).

    Args:
        models: one model per env, all with the same state size, actuators, sensors and time
            step; models of different ``data_layout`` are stepped in one rollout call per layout.
        frame_skip: physics steps per control step.
        nthread: threads of the rollout pool; None = the machine's cores (none for one env).
    """

    def __init__(self, models: Sequence[mujoco.MjModel], frame_skip: int, nthread: int | None = None) -> None:
        self.models = list(models)
        n = len(self.models)
        if n < 1:
            raise ValueError(f"a batch needs at least one env, got {n}")
        model = self.models[0]
        self.frame_skip = int(frame_skip)
        self.timestep = float(model.opt.timestep)
        nstate = mujoco.mj_stateSize(model, STATE_SPEC)
        self.nq, self.nv, self.nu = model.nq, model.nv, model.nu
        threads = (machine_cores() if nthread is None else int(nthread)) if n > 1 else 0
        self.nthread = threads
        self.chunk_size = one_chunk_per_thread(n, threads)
        self._pool: mujoco.rollout.Rollout | None = mujoco.rollout.Rollout(nthread=threads)  # None once closed
        self._check_layout(model, nstate)
        by_layout: dict[tuple[tuple[str, int], ...], list[int]] = {}
        layouts = {id(m): data_layout(m) for m in self.models}  # once per distinct model
        for i, m in enumerate(self.models):
            shape = (mujoco.mj_stateSize(m, STATE_SPEC), m.nu, m.nsensordata, float(m.opt.timestep))
            if shape != (nstate, model.nu, model.nsensordata, self.timestep):
                raise ValueError(f"model {i} differs from model 0 in its state, actuators, sensors or time step")
            by_layout.setdefault(layouts[id(m)], []).append(i)
        # Per layout: its rows and the MjData of each rollout thread.
        self._layouts = [
            (np.array(ids), [mujoco.MjData(self.models[ids[0]]) for _ in range(max(threads, 1))])
            for ids in by_layout.values()
        ]
        self._reset_states = np.zeros((n, nstate))  # per env: time 0, qpos0, at rest (mj_resetData)
        for i, m in enumerate(self.models):
            mujoco.mj_getState(m, mujoco.MjData(m), self._reset_states[i], STATE_SPEC)
        self.state = self._reset_states.copy()
        self._control = np.zeros((n, self.frame_skip, self.nu))
        self._out = np.zeros((n, self.frame_skip, nstate))
        self._sensor = np.zeros((n, self.frame_skip, model.nsensordata))

    @property
    def num_envs(self) -> int:
        return self.state.shape[0]

    @property
    def control(self) -> np.ndarray:
        """(N, nu) the torques the last step held [Nm] (a view)."""
        return self._control[:, 0]

    @property
    def time(self) -> np.ndarray:
        """(N,) physics time [s] (a view)."""
        return self.state[:, 0]

    @property
    def qpos(self) -> np.ndarray:
        """(N, nq) joint angles [rad] (a view)."""
        return self.state[:, 1 : 1 + self.nq]

    @property
    def qvel(self) -> np.ndarray:
        """(N, nv) joint velocities [rad/s] (a view)."""
        return self.state[:, 1 + self.nq : 1 + self.nq + self.nv]

    @staticmethod
    def _check_layout(model: mujoco.MjModel, nstate: int) -> None:
        """``time``, ``qpos``, ``qvel`` are views of the state rows: check MuJoCo's layout once."""
        data = mujoco.MjData(model)
        data.time, data.qpos[:], data.qvel[:] = 0.5, np.arange(1, model.nq + 1), -np.arange(1, model.nv + 1)
        probe = np.zeros(nstate)
        mujoco.mj_getState(model, data, probe, STATE_SPEC)
        expected = np.concatenate(([0.5], data.qpos, data.qvel))
        if not np.array_equal(probe[: 1 + model.nq + model.nv], expected):
            raise RuntimeError("MuJoCo's full-physics state no longer starts with time, qpos, qvel")

    def reset_rows(self, env_ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Put envs ``env_ids`` at time 0 in (qpos, qvel), shapes (k, nq), (k, nv), all else as
        MuJoCo's reset leaves it."""
        nq, nv = self.nq, self.nv
        self.state[env_ids] = self._reset_states[env_ids]
        self.state[env_ids, 1 : 1 + nq] = qpos
        self.state[env_ids, 1 + nq : 1 + nq + nv] = qvel

    def step(self, ctrl: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """Hold ``ctrl`` (N, nu) for ``frame_skip`` physics steps in every env, or in the envs of
        the bool mask ``active`` (the others keep their state and cost nothing); returns the (N,)
        bool mask of the envs that went unstable (their state is left as before the step)."""
        self._control[:] = ctrl[:, None, :]
        if active is None and len(self._layouts) == 1:  # the common batch: one call, no copies
            datas = self._layouts[0][1]
            self._rollout(self.models, datas, self.state, self._control, self._out, self._sensor, self.chunk_size)
            return self._advance(slice(None), self._out[:, -1])
        unstable = np.zeros(self.num_envs, dtype=bool)
        for rows, datas in self._layouts:
            ids = rows if active is None else rows[active[rows]]
            if ids.size:
                k = ids.size
                out, sensor = self._out[:k], self._sensor[:k]  # the leading rows serve as scratch
                models = [self.models[i] for i in ids.tolist()]
                chunk = one_chunk_per_thread(k, self.nthread)
                self._rollout(models, datas, self.state[ids], self._control[ids], out, sensor, chunk)
                unstable[ids] = self._advance(ids, out[:, -1])
        return unstable

    def _rollout(self, models, datas, state, control, out, sensor, chunk_size: int) -> None:
        if self._pool is None:  # closed: step on a new pool
            self._pool = mujoco.rollout.Rollout(nthread=self.nthread)
        self._pool.rollout(
            models,
            datas,
            state,
            control,
            skip_checks=True,
            nstep=self.frame_skip,
            state=out,
            sensordata=sensor,
            chunk_size=chunk_size,
        )

    def _advance(self, rows: np.ndarray | slice, final: np.ndarray) -> np.ndarray:
        """Take the final states of ``rows`` where the step was regular; their unstable mask."""
        before = self.state[rows]
        # MuJoCo's reset puts time back to 0 (+ one step); a regular control step adds frame_skip steps.
        advanced = final[:, 0] > before[:, 0] + (self.frame_skip - 0.5) * self.timestep
        unstable = ~(advanced & np.isfinite(final).all(axis=1))
        if isinstance(rows, slice) and not unstable.any():
            self.state[:] = final
        elif isinstance(rows, slice):
            self.state[~unstable] = final[~unstable]
        else:
            self.state[rows[~unstable]] = final[~unstable]
        return unstable

    def close(self) -> None:
        """Stop the thread pool; a later step starts a new one."""
        if self._pool is not None:
            self._pool.close()
            self._pool = None

    def __getstate__(self) -> dict[str, object]:
        """Everything but the thread pool (not picklable): a copy or an unpickled batch makes its
        own at its first step, as after ``close()``."""
        return {**self.__dict__, "_pool": None}
