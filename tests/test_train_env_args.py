"""puma-train's env section reaches the env: every key of ``EnvConfig``, set to a value other than
its default, is what the training env built from it has (``env_args.env_kwargs``).

``residual_controller`` is not here: the env holds a controller built from the name, not the name
(tests/test_train.py checks the base a residual env applies)."""

from __future__ import annotations

from dataclasses import fields, replace

import pytest

from puma_env.rewards import RewardWeights
from train.training.config import EnvConfig

NOT_DEFAULT = {
    "trajectory": "square",
    "frame_skip": 5,
    "friction_scale": 0.5,
    "payload": 0.5,
    "torque_noise_scale": 0.01,
    "observation_noise_scale": 0.01,
    "reward_weights": RewardWeights(position=2.0),
    "reset_noise_scale": 0.01,
    "max_position_error": 0.2,
    "action_mode": "residual",
    "residual_scale": 0.2,
    "payload_range": (0.0, 1.0),
    "friction_scale_range": (0.5, 1.5),
    "inertia_scale_range": (0.9, 1.1),
    "observe_previous_action": True,
    "observe_error_integral": True,
    "error_observation_gain": 2.0,
    "sensors": "encoders+tracker",
    "robot_model": "pumasim",
}


def test_every_env_key_but_the_residual_controllers_name_is_checked() -> None:
    assert sorted(NOT_DEFAULT) == sorted(f.name for f in fields(EnvConfig) if f.name != "residual_controller")


@pytest.mark.parametrize(("key", "value"), NOT_DEFAULT.items(), ids=NOT_DEFAULT)
def test_each_env_key_reaches_the_env_the_training_builds(key: str, value: object) -> None:
    from puma_env.trajectories import preset
    from train.training.sac import EnvFactory

    assert getattr(EnvConfig(), key) != value  # a value the env would not have anyway
    env = EnvFactory(replace(EnvConfig(), **{key: value}))()
    try:
        expected = preset(value) if key == "trajectory" else value
        assert getattr(env.unwrapped, key) == expected
    finally:
        env.close()
