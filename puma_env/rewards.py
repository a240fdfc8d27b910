"""The reward of ``PumaTrack-v0``: named terms for the whole pose, the effort and smooth actions.

Per step, with e_xy the tip's position error [m], e_alpha the tool angle's error [rad], a the
clipped action and a_prev the clipped action of the previous step (zero after a reset):

    reward_position    =  position    * (1 - tanh(|e_xy|    / position_scale))     in [0, position]
    reward_orientation =  orientation * (1 - tanh(|e_alpha| / orientation_scale))  in [0, orientation]
    reward_effort      = -effort      * |a|^2                                      in [-3 effort, 0]
    reward_smoothness  = -smoothness  * |a - a_prev|^2                             in [-12 smoothness, 0]

Position and orientation share one bounded, sloped form: positive (so ending an episode early
never pays), steepest at zero error (a gradient at sub-millimetre errors) and still sloped far from
the path. The default ``orientation_scale`` is ``position_scale`` divided by the model's tool length
L3 (``puma_env.model.default_link_lengths().l3``): a tool-angle error then costs what the same
displacement of the tool's far end would (a dataclass default is a number: a test holds the two equal).
The default ``smoothness`` makes the step-to-step torque change of a policy as rough as the first
shipped torque-mode one (Sigma|delta tau| 30x OSC's) cost 0.09-0.14 per step, a tenth of the
position term, and OSC's own change 3.5e-5-5.6e-5; that policy's 160-390 mrad tool-angle error costs
0.44-0.53 per step of the orientation term, OSC's 2-3 mrad 0.005-0.008. ``python -m
train.studies.reward_terms`` measures these (every term per step, for OSC and the shipped policies, on C4
and the test set; the policy's figures were measured at commit 78f7556, on the first shipped policies,
OSC's smoothness term again with today's OSC).

``reward_terms`` works on floats and on arrays with a leading env axis alike.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from puma_env.validation import check_number

REWARD_TERMS: tuple[str, ...] = ("reward_position", "reward_orientation", "reward_effort", "reward_smoothness")


@dataclass(frozen=True)
class RewardWeights:
    """The weights and scales of the reward terms (the formulas: the module doc,
    ``help(puma_env.rewards)``); every one >= 0, the scales > 0.

    Attributes:
        position: the position term's weight, its most per step.
        position_scale: the position error [m] at which the position term has lost tanh(1) = 76 %.
        orientation: the orientation term's weight, its most per step.
        orientation_scale: the same for the tool angle's error [rad]; the default is position_scale / L3.
        effort: the weight on |a|^2, a the clipped action.
        smoothness: the weight on |a - a_prev|^2, a_prev the previous step's clipped action.
    """

    position: float = 1.0
    position_scale: float = 0.05
    orientation: float = 1.0
    orientation_scale: float = 0.3125  # position_scale / the model's L3 (tests/test_rewards.py)
    effort: float = 0.001
    smoothness: float = 1.0

    def __post_init__(self) -> None:
        scales = {"position_scale": "m", "orientation_scale": "rad"}  # divisors: 0 is refused too
        for f in fields(self):
            unit = scales.get(f.name)
            check_number(
                f"reward weight {f.name}", getattr(self, f.name), 0.0, strict=unit is not None, unit=unit or ""
            )
        low, high = self.bounds
        sides = (("the highest, position + orientation,", high), ("the lowest, -3 effort - 12 smoothness,", low))
        for side, value in sides:
            if not np.isfinite(value):
                raise ValueError(f"reward weights must keep every step's reward finite, but {side} is {value}")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, float]) -> RewardWeights:
        valid = [f.name for f in fields(cls)]
        unknown = sorted(set(mapping) - set(valid))
        if unknown:
            raise ValueError(f"unknown reward weight(s) {unknown}; valid: {valid}")
        return cls(**dict(mapping))

    @property
    def bounds(self) -> tuple[float, float]:
        """(lowest, highest) reward of one step (actions in [-1, 1]^3)."""
        return -3.0 * self.effort - 12.0 * self.smoothness, self.position + self.orientation


def reward_terms(
    weights: RewardWeights, position_error: Any, orientation_error: Any, action: Any, previous_action: Any
) -> dict[str, Any]:
    """The four named terms (``REWARD_TERMS``): numbers for one env (errors as numbers, actions as
    3 numbers), arrays of shape (N,) for errors of shape (N,) and actions of shape (N, 3)."""
    w = weights
    a = np.asarray(action, dtype=float)
    change = a - np.asarray(previous_action, dtype=float)
    return {
        "reward_position": w.position * (1.0 - np.tanh(np.abs(position_error) / w.position_scale)),
        "reward_orientation": w.orientation * (1.0 - np.tanh(np.abs(orientation_error) / w.orientation_scale)),
        "reward_effort": -w.effort * np.vecdot(a, a),
        "reward_smoothness": -w.smoothness * np.vecdot(change, change),
    }
