"""Replay the log's step experiment on a plant: the log's controller, from the log's start state
(``puma_env.identification.replay``, on the sample log by default).

The log's controller is a joint PD with gravity compensation, tau = kp (q_d - q) - kv dq + G(q), with
kp = 400 Nm/rad and kv = 40 Nm s/rad on every joint, clipped to the torque limits, held for one log
period (2.0142 ms). ``python -m benchmarks.pumasim torques`` shows how well that law (with G of the
full PUMA chain) reproduces the logged torques.
"""

from __future__ import annotations

import mujoco

from benchmarks.pumasim.log import StepLog, load_log
from puma_env.identification import replay as replays
from puma_env.identification.replay import KP, KV, REPLAY_DURATION, RISE_DURATION, Law, Replay, bias_torque

__all__ = ["KP", "KV", "REPLAY_DURATION", "RISE_DURATION", "Law", "Replay", "bias_torque", "replay"]


def replay(
    plant: mujoco.MjModel,
    law: Law,
    log: StepLog | None = None,
    duration: float = REPLAY_DURATION,
    substeps: int = 2,
    delay: int = 0,
    fit_duration: float = RISE_DURATION,
) -> Replay:
    """``puma_env.identification.replay.replay`` on ``log`` (the sample log by default): ``duration``
    s after the step, ``substeps`` physics steps per log period, each torque ``delay`` periods late,
    the first ``fit_duration`` s the fit window."""
    log = load_log() if log is None else log
    return replays.replay(plant, law, log, duration, substeps=substeps, delay=delay, fit_duration=fit_duration)
