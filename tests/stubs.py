"""Small stand-ins the tests share."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Fixed:
    """A task trajectory that sits at one pose (for saturation and convergence tests)."""

    pose: tuple[float, float, float]
    duration: float = 1.0
    space: str = "task"

    def sample(self, t):
        shape = (*np.shape(t), 3)
        return np.broadcast_to(self.pose, shape).copy(), np.zeros(shape), np.zeros(shape)
