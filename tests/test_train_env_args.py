"""puma-train's env section reaches the env: every key of ``EnvConfig``, set to a value other than
its default, is what the training env built from it has (``env_args.env_kwargs``); a trajectory
mapping is held frozen, and still written to and read back from a run's config.yaml.

``residual_controller`` is not here: the env holds a controller built from the name, not the name
(tests/test_train.py checks the base a residual env applies)."""

from __future__ import annotations

import pickle
from dataclasses import fields, replace

import pytest
import yaml

from puma_env.rewards import RewardWeights
from train.training.config import EnvConfig, TrainConfig, dump_config, env_trajectory, from_mapping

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


def test_a_trajectory_mapping_cannot_change_once_checked() -> None:
    given = {"type": "circle", "radius": 0.2, "center": [0.6, 0.35]}
    config = EnvConfig(trajectory=given)
    given["radius"] = 0.9  # the caller's mapping: not the config's
    with pytest.raises(TypeError):
        config.trajectory["radius"] = 0.9  # type: ignore[index]
    with pytest.raises(AttributeError):
        config.trajectory["center"].append(0.0)  # type: ignore[index]
    assert config.trajectory == {"type": "circle", "radius": 0.2, "center": [0.6, 0.35]}
    distribution = EnvConfig(trajectory={"distribution": {"speed": [0.1, 0.3]}}).trajectory
    with pytest.raises(TypeError):
        distribution["distribution"]["speed"] = [0.1, 5.0]  # type: ignore[index]


def test_a_frozen_trajectory_mapping_goes_to_the_env_yaml_and_a_worker_as_plain_data() -> None:
    env = EnvConfig(trajectory={"type": "circle", "radius": 0.2, "center": [0.6, 0.35]})
    plain = env_trajectory(env.trajectory)  # what the env is built with: its own, plain copy
    assert type(plain) is dict and plain == {"type": "circle", "radius": 0.2, "center": [0.6, 0.35]}
    config = TrainConfig(env=env)
    text = dump_config(config)
    assert "center:\n    - 0.6\n    - 0.35\n" in text  # the config.yaml of a run
    assert from_mapping(TrainConfig, yaml.safe_load(text)) == config
    assert pickle.loads(pickle.dumps(config)) == config  # as a SubprocVecEnv worker gets it
