"""puma-train with PPO: a smoke run on the native vector env with VecNormalize, the statistics saved
with every model and applied by puma-eval, resume, the ppo section's validation.

Every run here uses configs/ppo_smoke.yaml (1 s episodes, [16, 16] networks, 4 envs, rollouts of 64
env steps, normalized observations and rewards): 128 env steps, an evaluation and a checkpoint every 64.
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3 import PPO
from train_helpers import ROOT, set_args

from train.algorithms import NormalizedPolicy, read_vec_normalize, vec_normalize_file
from train.evaluation.specs import load_policy, policy_spec
from train.training.artifacts import RunPaths, latest_checkpoint, read_eval_rows
from train.training.cli import main
from train.training.config import NormalizeConfig, load_config

PPO_SMOKE = ROOT / "configs" / "ppo_smoke.yaml"


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ppo") / "run"
    assert main([str(PPO_SMOKE), "--out", str(out), "--quiet"]) == 0
    return out


def test_a_ppo_run_writes_every_file_with_its_statistics(ppo_run: Path) -> None:
    paths = RunPaths(ppo_run)
    for path in (paths.model, paths.config, paths.eval_csv, paths.learning_curve, paths.best_model):
        assert path.is_file(), path
        if path.suffix == ".zip":
            assert vec_normalize_file(path).is_file(), f"no statistics beside {path}"
    assert [r.timesteps for r in read_eval_rows(paths.eval_csv)] == [64, 128]
    names = sorted(p.name for p in paths.checkpoints.iterdir())
    assert names == ["sac_128_steps.zip", "sac_64_steps.zip", "sac_vecnormalize_128_steps.pkl",
                     "sac_vecnormalize_64_steps.pkl"]  # fmt: skip
    assert [p.name for p in paths.tensorboard.iterdir()] == ["PPO_1"]
    model = PPO.load(paths.model, device="cpu")
    assert model.num_timesteps == 128 and model.n_envs == 4 and model.n_steps == 16
    assert model.policy.log_std.detach().numpy() == pytest.approx(-2.0, abs=0.1)
    # the statistics saw every training step (4 envs x 128 / 4 steps), and rewards were normalized
    stats = read_vec_normalize(vec_normalize_file(paths.model))
    assert stats.obs_rms.count == pytest.approx(128 + 4, abs=1e-3)  # SB3 counts from epsilon 1e-4
    assert stats.norm_obs and stats.norm_reward


def test_puma_eval_applies_the_statistics_the_policy_was_trained_with(ppo_run: Path) -> None:
    import gymnasium as gym

    import puma_env

    spec = policy_spec(ppo_run)
    assert spec.algorithm == "ppo" and spec.describe().startswith("run (PPO, torque, ")
    policy = load_policy(spec)
    assert isinstance(policy, NormalizedPolicy)
    env = gym.make(puma_env.ENV_ID, trajectory={"type": "circle", "turns": 0.2})
    obs, _ = env.reset(seed=1)
    stats = read_vec_normalize(vec_normalize_file(RunPaths(ppo_run).model))
    expected = (obs - stats.obs_rms.mean) / np.sqrt(stats.obs_rms.var + stats.epsilon)
    assert policy.normalize(obs) == pytest.approx(np.clip(expected, -10, 10).astype(np.float32), rel=1e-5)
    action, _ = policy.predict(obs, deterministic=True)
    model = policy.model
    assert np.array_equal(action, model.predict(policy.normalize(obs), deterministic=True)[0])
    assert not np.array_equal(action, model.predict(obs, deterministic=True)[0])  # raw obs act otherwise
    batch = np.stack([obs, obs])
    assert policy.predict(batch, deterministic=True)[0].shape == (2, 3)


def test_a_run_without_normalization_loads_as_the_bare_model(tmp_path: Path) -> None:
    out = tmp_path / "plain"
    overrides = set_args("normalize.observation=false", "normalize.reward=false", "total_steps=64", "eval_freq=64")
    assert main([str(PPO_SMOKE), "--out", str(out), *overrides, "-q"]) == 0
    assert not list(out.rglob("*vecnormalize*"))
    assert isinstance(load_policy(policy_spec(out)), PPO)


def test_resume_continues_with_the_checkpoints_statistics(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    assert main([str(PPO_SMOKE), "--out", str(out), *set_args("total_steps=64"), "-q"]) == 0
    paths = RunPaths(out)
    first = read_vec_normalize(latest_checkpoint(paths).vec_normalize).obs_rms.count
    capsys.readouterr()
    assert main([str(PPO_SMOKE), "--out", str(out), *set_args("total_steps=128"), "--resume", "-q"]) == 0
    assert "replay buffer" not in capsys.readouterr().err  # PPO has none to miss
    assert PPO.load(paths.model, device="cpu").num_timesteps == 128
    assert [r.timesteps for r in read_eval_rows(paths.eval_csv)] == [64, 128]
    # the resumed run went on counting in the statistics it saved, not in fresh ones: its first
    # reset of the 4 envs and 64 env steps
    assert read_vec_normalize(vec_normalize_file(paths.model)).obs_rms.count == pytest.approx(first + 4 + 64)


def test_a_checkpoint_is_the_model_after_its_steps_update(ppo_run: Path) -> None:
    # Before: the checkpoint of 64 steps was saved before the update of the rollout that ended
    # there (0 updates, not 2), so a resume from it lost that update.
    checkpoint = PPO.load(RunPaths(ppo_run).checkpoints / "sac_64_steps.zip", device="cpu")
    assert (checkpoint.num_timesteps, checkpoint._n_updates) == (64, 2)  # one rollout, n_epochs 2
    final = PPO.load(RunPaths(ppo_run).model, device="cpu")
    assert (final.num_timesteps, final._n_updates) == (128, 4)
    assert latest_checkpoint(RunPaths(ppo_run)).steps == 128


def test_resume_of_a_normalized_run_needs_its_statistics(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    assert main([str(PPO_SMOKE), "--out", str(out), *set_args("total_steps=64"), "-q"]) == 0
    vec_normalize_file(latest_checkpoint(RunPaths(out)).model).unlink()
    with pytest.raises(SystemExit):
        main([str(PPO_SMOKE), "--out", str(out), *set_args("total_steps=128"), "--resume", "-q"])
    assert "no VecNormalize statistics beside" in capsys.readouterr().err


def test_a_checkpoint_of_another_algorithm_is_refused_in_one_line(ppo_run: Path, tmp_path: Path, capsys) -> None:
    import shutil

    out = tmp_path / "run"  # a PPO run's checkpoints without its config.yaml, resumed with a SAC config
    shutil.copytree(RunPaths(ppo_run).checkpoints, RunPaths(out).checkpoints)
    with pytest.raises(SystemExit) as exit_:
        main([str(ROOT / "configs" / "sac_smoke.yaml"), "--out", str(out), "--resume", "-q"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"puma-train: error: --resume: {str(latest_checkpoint(RunPaths(out)).model)!r} does not load")
    assert "as a SAC model of this config" in err


def test_zero_initial_mean_starts_ppo_at_action_zero(tmp_path: Path) -> None:
    from train.training.sac import Trainer

    trainer = Trainer(load_config(PPO_SMOKE, ["ppo.policy_kwargs.zero_initial_mean=true"], str(tmp_path)), verbose=0)
    try:
        obs = np.random.default_rng(0).normal(size=(5, *trainer.env.observation_space.shape))
        assert np.all(trainer.model.predict(obs, deterministic=True)[0] == 0.0)
    finally:
        trainer.close()


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("ppo.batch_size=65", "ppo.batch_size must be at most ppo.n_steps * n_envs = 64 (one rollout), got 65"),
        ("ppo.batch_size=1", "ppo.batch_size must be a whole number >= 2, got 1"),
        # SB3 would train a whole rollout (64 env steps here) for total_steps=10
        ("total_steps=10", "total_steps must be at least ppo.n_steps * n_envs = 64 with PPO (one rollout), got 10"),
        ("ppo.gae_lambda=1.5", "ppo.gae_lambda must be a finite number in [0, 1], got 1.5"),
        ("ppo.target_kl=0", "ppo.target_kl must be a finite number > 0 or null, got 0.0"),
        ("ppo.clip_range=0", "ppo.clip_range must be a finite number > 0, got 0.0"),
        ("ppo.ent_coef=-0.1", "ppo.ent_coef must be a finite number >= 0, got -0.1"),
        ("ppo.n_epochs=0", "ppo.n_epochs must be a whole number >= 1, got 0"),
        (
            "ppo.learning_rate_schedule=cosine",
            "ppo.learning_rate_schedule must be one of ['constant', 'linear'], got 'cosine'",
        ),
        ("normalize.clip_observation=0", "normalize.clip_observation must be a finite number > 0, got 0.0"),
        (
            "normalize.obs=true",
            "unknown config key 'normalize.obs'; valid keys at 'normalize': "
            + ", ".join(f.name for f in fields(NormalizeConfig)),
        ),
    ],
)
def test_the_ppo_and_normalize_sections_are_validated(override: str, message: str) -> None:
    with pytest.raises(ValueError) as error:
        load_config(PPO_SMOKE, [override])
    assert str(error.value) == message


def test_shipped_ppo_configs_are_valid_and_train_ppo() -> None:
    from dataclasses import replace

    config = load_config(ROOT / "configs" / "ppo_torque.yaml")
    assert config.algorithm == "ppo" and config.vec_env == "native" and config.n_envs == 32
    assert (config.env.payload_range, config.env.friction_scale_range) == ((0.0, 1.5), (1.0, 1.5))
    sac_env = load_config(ROOT / "configs" / "sac_torque.yaml").env
    # the same paths, observation and reward as the SAC torque policy, the errors observed 3 x finer;
    # the plant drawn per episode
    assert config.env.error_observation_gain == 3.0 and sac_env.error_observation_gain == 1.0
    assert replace(config.env, payload_range=None, friction_scale_range=None, error_observation_gain=1.0) == sac_env
    residual = load_config(ROOT / "configs" / "ppo_residual.yaml")
    assert residual.env == load_config(ROOT / "configs" / "sac_residual.yaml").env  # SAC's residual task
    assert residual.ppo == replace(config.ppo, policy_kwargs=replace(config.ppo.policy_kwargs, zero_initial_mean=True))


def test_the_training_profile_names_where_the_time_goes(capsys) -> None:
    from train.studies.training_profile import main as profile

    assert profile([str(PPO_SMOKE), "--steps", "128", "--top", "40"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{PPO_SMOKE}: 128 env steps in ")
    assert "collect_rollouts" in out and "(train)" in out  # the env side and the learner, each with its time


def test_a_resumes_overrides_are_checked_against_the_runs_own_config_not_the_commands(tmp_path, capsys) -> None:
    from train.training.config import dump_config

    out = tmp_path / "short_rollouts"
    run = set_args("ppo.n_steps=8", "total_steps=32", "eval_freq=32", "checkpoint_freq=32")  # rollouts of 8 x 4
    paths = RunPaths(out)
    paths.checkpoints.mkdir(parents=True)
    paths.checkpoint(32).write_bytes(b"")  # only its name counts for the check
    paths.config.write_text(dump_config(load_config(PPO_SMOKE, run[1::2], str(out))), encoding="utf-8")
    # 48 steps are less than one rollout of the file's (16 x 4 env steps), more than one of the run's (8 x 4).
    assert main([str(PPO_SMOKE), "--out", str(out), "--resume", "--check", "--set", "total_steps=48"]) == 0
    printed = capsys.readouterr().out
    assert "total_steps: 48" in printed and "n_steps: 8" in printed
    seeds = ["--seeds", "0", "--resume", "--check", "--set", "total_steps=48"]
    seed_run = RunPaths(tmp_path / "seeds" / "seed_0")
    seed_run.checkpoints.mkdir(parents=True)
    seed_run.checkpoint(32).write_bytes(b"")
    seed_run.config.write_text(
        dump_config(load_config(PPO_SMOKE, [*run[1::2], "seed=0"], str(seed_run.root))), encoding="utf-8"
    )
    assert main([str(PPO_SMOKE), "--out", str(tmp_path / "seeds"), *seeds]) == 0
    assert "total_steps: 48" in capsys.readouterr().out


@pytest.mark.parametrize("algorithm", ["ppo", "sac"])
def test_a_stop_during_an_update_lets_it_finish_and_stops_before_the_next_rollout(
    algorithm: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # SIGTERM (as Ctrl-C) arrives as the first update begins; before, it cut PPO's epochs short.
    import os
    import signal

    from stable_baselines3 import SAC

    cls = PPO if algorithm == "ppo" else SAC
    original, sent, updates = cls.train, [], []

    def train(self, *args, **kwargs):
        if not sent:
            sent.append(os.getpid())
            os.kill(os.getpid(), signal.SIGTERM)
        original(self, *args, **kwargs)
        updates.append(self._n_updates)

    monkeypatch.setattr(cls, "train", train)
    out = tmp_path / "run"
    config = PPO_SMOKE if algorithm == "ppo" else ROOT / "configs" / "sac_smoke.yaml"
    small = set_args("total_steps=256", "sac.learning_starts=16", "eval_freq=256")  # none before the stop
    assert main([str(config), "--out", str(out), *small, "-q"]) == 130  # interrupted
    model = cls.load(RunPaths(out).model, device="cpu")
    assert updates == [model._n_updates] and model._n_updates > 0  # one whole update, then the stop
    if algorithm == "ppo":
        assert model._n_updates == model.n_epochs and model.num_timesteps == model.n_steps * model.n_envs


def test_an_update_that_fails_gives_ctrl_c_its_handler_back(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import signal

    def broken(self, *args, **kwargs):
        raise RuntimeError("the update failed")

    monkeypatch.setattr(PPO, "train", broken)
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(RuntimeError, match="the update failed"):
        main([str(PPO_SMOKE), "--out", str(tmp_path / "run"), "-q"])
    assert signal.getsignal(signal.SIGINT) == before  # not the handler that held stops during the update
