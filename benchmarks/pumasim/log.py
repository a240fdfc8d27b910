"""The course simulator's sample log (``pumasim_step_log.tsv``, see README.md for its provenance)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

LOG_PATH = Path(__file__).resolve().parent / "pumasim_step_log.tsv"
N_COLUMNS = 22


@dataclass(frozen=True)
class StepLog:
    """The log's columns: time [s], q, dq, q_desired [rad, rad/s], torque [Nm], tip pose x, y, alpha
    [m, m, rad] and its rate [m/s, m/s, rad/s], one row per control step."""

    time: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_desired: np.ndarray
    torque: np.ndarray
    pose: np.ndarray
    pose_rate: np.ndarray

    @property
    def step_index(self) -> int:
        """The first row with the new set point (its q, dq are still the rest state)."""
        changed = np.any(self.q_desired != self.q_desired[0], axis=1)
        return int(np.argmax(changed))

    @property
    def control_period(self) -> float:
        """The mean time between rows [s] (2.0142 ms)."""
        return float(np.mean(np.diff(self.time)))


@cache
def load_log(path: Path = LOG_PATH) -> StepLog:
    data = np.loadtxt(path)
    if data.ndim != 2 or data.shape[1] != N_COLUMNS:
        raise ValueError(f"{path}: expected {N_COLUMNS} tab-separated columns, got shape {data.shape}")
    for array in (data,):
        array.setflags(write=False)
    return StepLog(
        time=data[:, 0],
        q=data[:, 1:4],
        dq=data[:, 4:7],
        q_desired=data[:, 7:10],
        torque=data[:, 10:13],
        pose=data[:, 13:16],
        pose_rate=data[:, 16:19],
    )
