"""The tracking reward: named terms over a batch of envs."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class RewardWeights:
    """reward = position + orientation + effort, each a named term in ``info``:

    * ``reward_position = position * (1 - tanh(|e_xy| / position_scale))`` (bounded, in [0, position])
    * ``reward_orientation = -orientation * |e_alpha|``
    * ``reward_effort = -effort * |a|^2`` (a: the clipped action)
    """

    position: float = 1.0
    position_scale: float = 0.05  # m
    orientation: float = 0.1  # 1/rad
    effort: float = 0.001

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ValueError(f"reward weight {f.name} must be a finite number >= 0, got {value!r}")
        if self.position_scale <= 0:
            raise ValueError(f"reward weight position_scale must be > 0 [m], got {self.position_scale!r}")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, float]) -> RewardWeights:
        valid = [f.name for f in fields(cls)]
        unknown = sorted(set(mapping) - set(valid))
        if unknown:
            raise ValueError(f"unknown reward weight(s) {unknown}; valid: {valid}")
        return cls(**dict(mapping))


REWARD_TERMS: tuple[str, ...] = ("reward_position", "reward_orientation", "reward_effort")


def reward_terms(
    weights: RewardWeights, position_error: np.ndarray, orientation_error: np.ndarray, action: np.ndarray
) -> dict[str, np.ndarray]:
    """The named terms, each of shape (N,), for errors (N,) [m], [rad] and clipped actions (N, 3)."""
    return {
        "reward_position": weights.position * (1.0 - np.tanh(position_error / weights.position_scale)),
        "reward_orientation": -weights.orientation * orientation_error,
        "reward_effort": -weights.effort * np.sum(action * action, axis=-1),
    }
