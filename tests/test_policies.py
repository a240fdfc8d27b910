"""The shipped learned policies (policies/<name>/): they load, and run a whole nominal episode."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from puma_env.model import torque_limits
from train.evaluation import episodes
from train.evaluation import specs as controller_specs
from train.evaluation.scenarios import get_scenario

SHIPPED = controller_specs.SHIPPED_POLICIES


def test_both_policies_are_shipped_with_config_and_eval_csv():
    specs, notes = controller_specs.discover_policies()
    assert notes == []
    assert sorted(s.name for s in specs) == sorted(SHIPPED)
    for name in SHIPPED:
        folder = controller_specs.POLICIES_DIR / name
        assert (folder / "model.zip").stat().st_size < 5_000_000  # a few MB at most
        config = yaml.safe_load((folder / "config.yaml").read_text())
        assert config["env"]["action_mode"] == ("residual" if "residual" in name else "torque")
        rows = (folder / "eval.csv").read_text().splitlines()
        assert rows[0].startswith("timesteps,") and len(rows) > 2


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policy_runs_a_full_episode(name):
    import torch

    torch.set_num_threads(1)
    spec = controller_specs.policy_spec(controller_specs.POLICIES_DIR / name / "model.zip")
    model = controller_specs.load_policy(spec)
    # Saved with the env's unbounded observation space (why it stays so: PumaTrackEnv's docstring).
    assert np.all(model.observation_space.low == -np.inf) and np.all(model.observation_space.high == np.inf)
    log = episodes.run_episode(spec, get_scenario("nominal"), seed=0, model=model)
    assert not log.terminated and log.steps == 2000
    for values in (log.q, log.dq, log.x, log.torque, log.position_error, log.reward):
        assert np.isfinite(values).all()
    assert np.all(np.abs(log.torque) <= torque_limits() + 1e-12)


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policy_runs_every_test_set_path_with_finite_outputs(name):
    """The first 3 s of each of the 24 unseen paths (a whole pass is ``puma-eval --scenarios unseen_paths``),
    all paths as the envs of one vector env (env i is the single env of path i), one predict a step."""
    import torch

    from puma_env.vector import PumaTrackVectorEnv

    torch.set_num_threads(1)
    spec = controller_specs.policy_spec(controller_specs.POLICIES_DIR / name / "model.zip")
    model = controller_specs.load_policy(spec)
    paths = get_scenario("unseen_paths").path_scenarios()
    assert len(paths) >= 20
    kwargs = episodes.env_kwargs(spec, paths[0])
    for key in episodes.PER_ENV_KEYS:  # what differs from path to path; the rest is the scenario's
        kwargs[key] = [path.env_kwargs.get(key, episodes.PER_ENV_DEFAULTS[key]) for path in paths]
    assert len({episodes.Run(path, 0).shared_kwargs() for path in paths}) == 1
    venv = PumaTrackVectorEnv(num_envs=len(paths), autoreset_mode="disabled", **kwargs)
    try:
        obs, _ = venv.reset(seed=[0] * len(paths))
        ended = np.zeros(len(paths), dtype=bool)
        for _ in range(300):
            obs, reward, terminated, truncated, info = venv.step(model.predict(obs, deterministic=True)[0])
            assert np.isfinite(obs).all() and np.isfinite(reward).all() and np.isfinite(info["torque"]).all()
            assert not terminated.any()
            ended |= truncated
            if ended.all():
                break
    finally:
        venv.close()


def test_the_default_run_plays_the_tracker_policy_only_on_the_course_simulator():
    from train.evaluation.scenarios import DEFAULT_SCENARIOS, get_scenarios
    from train.evaluation.selection import on_robot_models, playing, select_controllers

    shipped, _ = controller_specs.discover_policies()
    default, _ = select_controllers(None, shipped, [], has_sb3=True)
    assert {s.name: s.only_scenarios for s in default}["ppo_torque_tracker"] == ("pumasim", "pumasim_tracker")
    names = [
        s.name
        for s in playing(on_robot_models(default, get_scenarios(DEFAULT_SCENARIOS)), get_scenarios(DEFAULT_SCENARIOS))
    ]
    assert "ppo_torque_tracker" not in names and "ppo_torque" in names
    on_pumasim = get_scenarios(["pumasim", "pumasim_tracker"])
    assert "ppo_torque_tracker" in [s.name for s in playing(on_robot_models(default, on_pumasim), on_pumasim)]
    named, _ = select_controllers(["ppo_torque_tracker"], shipped, [], has_sb3=True)
    assert named[0].only_scenarios is None  # named, it plays everywhere


def test_the_tracker_policy_was_trained_with_a_tracker_under_randomized_dynamics():
    config = yaml.safe_load((controller_specs.POLICIES_DIR / "ppo_torque_tracker" / "config.yaml").read_text())
    env = config["env"]
    assert env["sensors"] == "encoders+tracker" and config["algorithm"] == "ppo"
    assert env["payload_range"] == [0.0, 1.5] and env["friction_scale_range"] == [1.0, 3.5]
    assert env["inertia_scale_range"] == [0.8, 1.3]
