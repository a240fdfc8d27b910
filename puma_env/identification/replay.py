"""Replay a log's joint law on a plant: the law, from the log's state at its step row.

The course simulator's law is a joint PD with gravity compensation, tau = kp (q_d - q) - kv dq + G(q)
(kp = 400 Nm/rad, kv = 40 Nm s/rad on every joint in its sample log), clipped to the torque limits,
held for one log period.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from puma_env.identification.log import StepLog

KP = 400.0  # Nm/rad
KV = 40.0  # Nm s/rad
REPLAY_DURATION = 0.8  # s after the step
RISE_DURATION = 0.25  # s: the fit window; the rest of the replay is held back


def window_rows(duration: float, period: float) -> int:
    """The rows after the step that a window of ``duration`` s holds: the fit uses the step row and
    the ones after it up to this count, the replay's rows 1 .. this count are the fitted ones."""
    return round(duration / period)


@dataclass(frozen=True)
class Law:
    """tau = kp (q_d - q) - kv dq + G(q) [+ C(q, dq) dq], G and C from ``bias_model``; kp, kv one
    number for every joint or one per joint."""

    bias_model: mujoco.MjModel
    coriolis: bool = False
    kp: float | np.ndarray = KP
    kv: float | np.ndarray = KV


@dataclass(frozen=True)
class Replay:
    time: np.ndarray  # s after the step, rows 1..n after the step row
    q: np.ndarray  # (n, 3) rad
    torque: np.ndarray  # (n, 3) Nm commanded at the rows 0..n-1
    log_q: np.ndarray  # (n, 3) rad, the log's q at the same rows
    fit_rows: int  # the first rows, those the fit window's torques drive; the rest are held back

    def rms(self, window: slice = slice(None)) -> np.ndarray:
        """RMS joint-angle error against the log [rad] per joint."""
        error = self.q[window] - self.log_q[window]
        return np.sqrt(np.mean(error**2, axis=0))

    def windows(self) -> dict[str, slice]:
        rise = slice(0, self.fit_rows)
        return {"rise (fit)": rise, "settling (held back)": slice(self.fit_rows, None), "all": slice(None)}


def bias_torque(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray, dq: np.ndarray | None) -> np.ndarray:
    """qfrc_bias of ``model`` at (q, dq): gravity, plus Coriolis and centrifugal terms when dq is given."""
    data.qpos[:] = q
    data.qvel[:] = 0.0 if dq is None else dq
    mujoco.mj_forward(model, data)
    return data.qfrc_bias.copy()


def replay(
    plant: mujoco.MjModel,
    law: Law,
    log: StepLog,
    duration: float = REPLAY_DURATION,
    substeps: int = 2,
    delay: int = 0,
    fit_duration: float = RISE_DURATION,
) -> Replay:
    """Step ``plant`` (a copy, timestep = log period / substeps) under ``law`` from the log's state at
    its step row, for ``duration`` seconds (at most to the log's end). ``delay`` holds each torque
    back by that many periods (the plant gets the pre-step torque meanwhile)."""
    k, h = log.step_index, log.control_period
    n = min(window_rows(duration, h), len(log.time) - k - 1)
    model = plant.__copy__()
    model.opt.timestep = h / substeps
    data = mujoco.MjData(model)
    data.qpos[:] = log.q[k]
    data.qvel[:] = log.dq[k]
    mujoco.mj_forward(model, data)
    bias_data = mujoco.MjData(law.bias_model)
    limits = model.actuator_ctrlrange[:, 1]
    pending = [log.torque[max(k - 1, 0)]] * delay
    q_out, tau_out = np.empty((n, 3)), np.empty((n, 3))
    for i in range(n):
        q, dq = data.qpos.copy(), data.qvel.copy()
        bias = bias_torque(law.bias_model, bias_data, q, dq if law.coriolis else None)
        tau = np.clip(law.kp * (log.q_desired[k + i] - q) - law.kv * dq + bias, -limits, limits)
        pending.append(tau)
        data.ctrl[:] = pending.pop(0)
        mujoco.mj_step(model, data, nstep=substeps)
        q_out[i], tau_out[i] = data.qpos, tau
    time = np.arange(1, n + 1) * h
    log_q = log.q[k + 1 : k + n + 1].copy()
    return Replay(time, q_out, tau_out, log_q, fit_rows=min(window_rows(fit_duration, h), n))
