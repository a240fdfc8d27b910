"""The training evaluation's eval.csv metrics against a hand computation."""

from __future__ import annotations

import math

import numpy as np
import pytest


def test_the_training_evaluation_metrics_equal_a_hand_computation(tmp_path):
    """The eval.csv metrics of one episode, on the numbers of test_metrics_equal_a_hand_computation."""
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    import puma_env  # noqa: F401  (registers the env)
    from train.training.artifacts import RunPaths
    from train.training.callbacks import TrackingEvalCallback

    callback = TrackingEvalCallback(DummyVecEnv([lambda: gym.make("PumaTrack-v0")]), RunPaths(tmp_path), 10, 1, 1)
    recorded = {}
    from types import SimpleNamespace

    callback.model = SimpleNamespace(logger=SimpleNamespace(record=lambda k, v: recorded.__setitem__(k, v)))
    e = [0.001, 0.002, 0.002]
    a = [0.0, 0.003, 0.004]
    tau = [[1.0, -2.0, 0.5], [3.0, -2.0, 0.0], [0.0, 1.0, 0.5]]
    for k in range(3):
        info = {"position_error": e[k], "orientation_error": a[k], "torque": np.array(tau[k])}
        callback._log_success_callback({"info": info, "i": 0, "done": k == 2}, {})
    assert callback._episode_rms == [pytest.approx(math.sqrt(9 / 3) * 1e-3)]
    assert callback._episode_max == [pytest.approx(0.002)]
    assert callback._episode_orientation == [pytest.approx(math.sqrt(25 / 3) * 1e-3)]
    assert callback._episode_variation == [pytest.approx(9.0)]
    assert callback._episode_length == [3]
    assert recorded["eval/tracking_rms_mm"] == pytest.approx(math.sqrt(3))
