"""The reward's weights against the model they are derived from."""

from __future__ import annotations

import pytest

from puma_env.model import default_link_lengths, link_lengths, load_model
from puma_env.rewards import RewardWeights


def test_the_default_orientation_scale_is_the_position_scale_over_the_models_tool_length():
    weights = RewardWeights()
    assert weights.orientation_scale == pytest.approx(weights.position_scale / default_link_lengths().l3, rel=1e-15)
    assert link_lengths(load_model(plant="pumasim")).l3 == pytest.approx(default_link_lengths().l3, rel=1e-15)
