"""What every controller here shares: its own nominal model, the torque clip and the saturation
flags of the last call."""

from __future__ import annotations

from typing import Any

import numpy as np

from controllers.base import Space, TorqueClip, Trajectory, as_state, check_trajectory
from controllers.nominal import NominalModel


class NominalModelController:
    """Base of the analytic controllers: ``config`` of type ``config_type`` (with ``kp``, ``kv``),
    dynamics from ``nominal`` (None builds ``NominalModel()``, the nominal parameters)."""

    def __init__(self, config: Any, config_type: type, nominal: NominalModel | None) -> None:
        if not isinstance(config, config_type):
            raise ValueError(f"config must be a {config_type.__name__}, got {type(config).__name__}")
        self.config = config
        self.nominal = NominalModel() if nominal is None else nominal
        self.torque_limits = self.nominal.torque_limits.copy()
        self._clip = TorqueClip(self.torque_limits)
        self._kp = config.kp
        self._kv = config.kv
        self.trajectory: Trajectory | None = None

    @property
    def saturated(self) -> np.ndarray:
        """bool[3] of the last call: where the unclipped torque exceeded the limit."""
        return self._clip.saturated

    def _state(self, t: float, q: np.ndarray, dq: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """The checked call arguments, once ``reset`` has given a trajectory."""
        state = as_state(t, q, dq)
        if self.trajectory is None:
            raise RuntimeError(f"call {type(self).__name__}.reset(trajectory) first")
        return state

    def _start(self, trajectory: Trajectory, spaces: tuple[Space, ...]) -> None:
        """Check and take a new trajectory; clear the saturation flags."""
        check_trajectory(trajectory, spaces, type(self).__name__)
        self.trajectory = trajectory
        self._clip.saturated = np.zeros(3, dtype=bool)
