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
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0))


def one_chunk_per_thread(num_envs: int, nthread: int) -> int:
    """The ``chunk_size`` that cuts ``num_envs`` plants into one chunk per rollout thread (the module
    doc); ``nthread`` 0 (no pool) is one chunk."""
    return -(-num_envs // max(nthread, 1))


class PlantBatch:
    """The physics of N plants, each row its own ``MjModel`` (the same object where they agree).

    Args:
        models: one model per env, all of one size signature (the same XML).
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
        self._pool = mujoco.rollout.Rollout(nthread=threads)
        self._datas = [mujoco.MjData(model) for _ in range(max(threads, 1))]
        self._check_layout(model, nstate)
        data = mujoco.MjData(model)
        self._reset_state = np.zeros(nstate)  # time 0, qpos0, at rest (mj_resetData)
        mujoco.mj_getState(model, data, self._reset_state, STATE_SPEC)
        self.state = np.tile(self._reset_state, (n, 1))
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
        self.state[env_ids] = self._reset_state
        self.state[env_ids, 1 : 1 + nq] = qpos
        self.state[env_ids, 1 + nq : 1 + nq + nv] = qvel

    def step(self, ctrl: np.ndarray) -> np.ndarray:
        """Hold ``ctrl`` (N, nu) for ``frame_skip`` physics steps in every env; returns the (N,)
        bool mask of the envs that went unstable (their state is left as before the step)."""
        self._control[:] = ctrl[:, None, :]
        self._pool.rollout(
            self.models,
            self._datas,
            self.state,
            self._control,
            skip_checks=True,
            nstep=self.frame_skip,
            state=self._out,
            sensordata=self._sensor,
            chunk_size=self.chunk_size,
        )
        final = self._out[:, -1]
        # MuJoCo's reset puts time back to 0 (+ one step); a regular control step adds frame_skip steps.
        advanced = final[:, 0] > self.state[:, 0] + (self.frame_skip - 0.5) * self.timestep
        unstable = ~(advanced & np.isfinite(final).all(axis=1))
        if unstable.any():
            self.state[~unstable] = final[~unstable]
        else:
            self.state[:] = final
        return unstable

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None  # type: ignore[assignment]
