"""Replay the log's step experiment on a plant: the log's controller, from the log's start state.

The log's controller is a joint PD with gravity compensation, tau = kp (q_d - q) - kv dq + G(q), with
kp = 400 Nm/rad and kv = 40 Nm s/rad on every joint, clipped to the torque limits, held for one log
period (2.0142 ms). ``python -m benchmarks.pumasim torques`` shows how well that law (with G of the
full PUMA chain) reproduces the logged torques.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from benchmarks.pumasim.log import StepLog, load_log

KP = 400.0  # Nm/rad
KV = 40.0  # Nm s/rad
REPLAY_DURATION = 0.8  # s after the step
RISE_DURATION = 0.25  # s: the fit window; the rest of the replay is held back


@dataclass(frozen=True)
class Law:
    """tau = kp (q_d - q) - kv dq + G(q) [+ C(q, dq) dq], G and C from ``bias_model``."""

    bias_model: mujoco.MjModel
    coriolis: bool = False
    kp: float = KP
    kv: float = KV


@dataclass(frozen=True)
class Replay:
    time: np.ndarray  # s after the step, rows 1..n after the step row
    q: np.ndarray  # (n, 3) rad
    torque: np.ndarray  # (n, 3) Nm commanded at the rows 0..n-1
    log_q: np.ndarray  # (n, 3) rad, the log's q at the same rows

    def rms(self, window: slice = slice(None)) -> np.ndarray:
        """RMS joint-angle error against the log [rad] per joint."""
        error = self.q[window] - self.log_q[window]
        return np.sqrt(np.mean(error**2, axis=0))

    def windows(self) -> dict[str, slice]:
        rise = int(np.searchsorted(self.time, RISE_DURATION, side="right"))
        return {"rise (fit)": slice(0, rise), "settling (held back)": slice(rise, None), "all": slice(None)}


def bias_torque(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray, dq: np.ndarray | None) -> np.ndarray:
    """qfrc_bias of ``model`` at (q, dq): gravity, plus Coriolis and centrifugal terms when dq is given."""
    data.qpos[:] = q
    data.qvel[:] = 0.0 if dq is None else dq
    mujoco.mj_forward(model, data)
    return data.qfrc_bias.copy()


def replay(
    plant: mujoco.MjModel,
    law: Law,
    log: StepLog | None = None,
    duration: float = REPLAY_DURATION,
    substeps: int = 2,
    delay: int = 0,
) -> Replay:
    """Step ``plant`` (a copy, timestep = log period / substeps) under ``law`` from the log's state at
    its step row, for ``duration`` seconds. ``delay`` holds each torque back by that many periods
    (the plant gets the pre-step torque meanwhile)."""
    log = load_log() if log is None else log
    k, h = log.step_index, log.control_period
    n = round(duration / h)
    model = plant.__copy__()
    model.opt.timestep = h / substeps
    data = mujoco.MjData(model)
    data.qpos[:] = log.q[k]
    data.qvel[:] = log.dq[k]
    mujoco.mj_forward(model, data)
    bias_data = mujoco.MjData(law.bias_model)
    limits = model.actuator_ctrlrange[:, 1]
    pending = [log.torque[k - 1]] * delay
    q_out, tau_out = np.empty((n, 3)), np.empty((n, 3))
    for i in range(n):
        q, dq = data.qpos.copy(), data.qvel.copy()
        bias = bias_torque(law.bias_model, bias_data, q, dq if law.coriolis else None)
        tau = np.clip(law.kp * (log.q_desired[k + i] - q) - law.kv * dq + bias, -limits, limits)
        pending.append(tau)
        data.ctrl[:] = pending.pop(0)
        mujoco.mj_step(model, data, nstep=substeps)
        q_out[i], tau_out[i] = data.qpos, tau
    return Replay(time=(np.arange(1, n + 1)) * h, q=q_out, torque=tau_out, log_q=log.q[k + 1 : k + n + 1].copy())
