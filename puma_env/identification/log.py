"""A log in the course simulator's format: one row per control step, tab-separated columns.

| columns | what | unit |
|---|---|---|
| 0 | time | s |
| 1-3 | q (planar joints, PUMA joints 2, 3, 5) | rad |
| 4-6 | dq | rad/s |
| 7-9 | q_d, the joint set point | rad |
| 10-12 | tau, the commanded joint torque | Nm |
| 13-15 | x, y, alpha of the tool tip (task frame) | m, m, rad |
| 16-18 | dx, dy, dalpha | m/s, m/s, rad/s |
| 19- | anything (the simulator writes zeros) | |

``read_step_log`` refuses a file it cannot use with one line naming the problem: a row with fewer
columns than the format or than the first row, a value that is not a finite number, a time that
does not increase, a dq whose integral is not q's travel (a missing or shifted column).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

COLUMNS = (
    "t", "q1", "q2", "q3", "dq1", "dq2", "dq3", "q_d1", "q_d2", "q_d3", "tau1", "tau2", "tau3",
    "x", "y", "alpha", "dx", "dy", "dalpha",
)  # fmt: skip
MIN_ROWS = 10
# dq integrated over the log (trapezoids) against q's own travel: the largest drift of q0 + integral
# from q, over the larger of the two travels. 0.007 on the shipped log, up to 0.09 printed to 1e-3
# rad, logged every 40 ms or dq lagging 5 ms; 0.23 or more with any one of the columns q1 to dq3
# left out (tests/test_identify_bad_logs.py measures each). An integral, unlike a difference
# quotient, does not amplify q's rounding.
MAX_RATE_DRIFT = 0.15
RATE_DRIFT_FLOOR = 0.01  # rad: a travel below it counts as this (a joint that barely moves)


class LogError(ValueError):
    """A log that cannot be read as the course simulator's format; the message is one line."""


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
        """The first row with a new set point (its q, dq are still the state before); 0 when the
        set point never changes."""
        changed = np.any(self.q_desired != self.q_desired[0], axis=1)
        return int(np.argmax(changed))

    @property
    def control_period(self) -> float:
        """The mean time between rows [s]."""
        return float(np.mean(np.diff(self.time)))


def _row_values(path: Path, number: int, line: str) -> list[float]:
    cells = line.split()
    if len(cells) < len(COLUMNS):
        raise LogError(
            f"{path}: row {number} has {len(cells)} columns, the format needs at least {len(COLUMNS)} "
            f"({', '.join(COLUMNS)}); missing from {COLUMNS[len(cells)]!r} on"
        )
    values = []
    for column, cell in enumerate(cells[: len(COLUMNS)]):
        try:
            value = float(cell)
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            raise LogError(
                f"{path}: row {number}, column {column} ({COLUMNS[column]}) is {cell!r}, not a finite number"
            )
        values.append(value)
    return values


def rate_drift(time: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Per joint, the largest |q - (q_0 + integral of dq)| over the rows [rad], over the larger of
    q's and the integral's travel (at least ``RATE_DRIFT_FLOOR``)."""
    integral = np.vstack([np.zeros(3), np.cumsum((dq[:-1] + dq[1:]) / 2 * np.diff(time)[:, None], axis=0)])
    drift = np.max(np.abs(q - q[0] - integral), axis=0)
    return drift / np.maximum(np.maximum(np.ptp(q, axis=0), np.ptp(integral, axis=0)), RATE_DRIFT_FLOOR)


def _check_rates(path: Path, time: np.ndarray, q: np.ndarray, dq: np.ndarray) -> None:
    """``LogError`` where a joint's dq is not the rate of its q (``rate_drift`` over ``MAX_RATE_DRIFT``)."""
    for j, drift in enumerate(rate_drift(time, q, dq)):
        if drift > MAX_RATE_DRIFT:
            raise LogError(
                f"{path}: column {4 + j} ({COLUMNS[4 + j]}) is not the rate of column {1 + j} ({COLUMNS[1 + j]}): "
                f"its integral drifts from q by {drift:.0%} of the joint's travel (a missing or shifted column?)"
            )


def read_step_log(path: str | os.PathLike[str]) -> StepLog:
    """The log at ``path`` (see the module doc); ``LogError`` naming the file and the problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise LogError(f"{path}: cannot read it ({getattr(error, 'strerror', None) or error})") from None
    lines = [(n, line) for n, line in enumerate(text.splitlines(), start=1) if line.strip()]
    for number, line in lines:  # before the rows' count: a commented log would get its columns named
        if line.lstrip().startswith(("#", "%")):
            raise LogError(
                f"{path}: line {number} is a comment ({line.strip()[:40]!r}); the course simulator's format has no "
                f"comment lines, only rows of {len(COLUMNS)} or more tab-separated numbers: remove it"
            )
    if len(lines) < MIN_ROWS:
        raise LogError(f"{path}: {len(lines)} rows; a log needs at least {MIN_ROWS}")
    data = np.array([_row_values(path, n, line) for n, line in lines])
    widths = [len(line.split()) for _, line in lines]
    if (k := next((k for k, width in enumerate(widths) if width != widths[0]), None)) is not None:
        raise LogError(
            f"{path}: row {lines[k][0]} has {widths[k]} columns where row {lines[0][0]} has {widths[0]}: "
            "every row must have the same columns"
        )
    steps = np.diff(data[:, 0])
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        raise LogError(
            f"{path}: time must increase from row to row, but row {lines[k][0]} has t = {float(data[k, 0])!r} "
            f"after t = {float(data[k - 1, 0])!r}"
        )
    _check_rates(path, data[:, 0], data[:, 1:4], data[:, 4:7])
    data.setflags(write=False)
    return StepLog(
        time=data[:, 0],
        q=data[:, 1:4],
        dq=data[:, 4:7],
        q_desired=data[:, 7:10],
        torque=data[:, 10:13],
        pose=data[:, 13:16],
        pose_rate=data[:, 16:19],
    )
