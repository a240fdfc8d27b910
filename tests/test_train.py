"""puma-train: smoke run, reload, reproducibility, resume, interrupt, config validation, residual mode.

Every run here uses configs/sac_smoke.yaml (1 s episodes, [16, 16] networks, a few hundred steps).
"""

from __future__ import annotations

import dataclasses
import math
import os
import signal
from dataclasses import astuple, fields, replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback

from train.artifacts import EVAL_COLUMNS, RunPaths, latest_checkpoint, read_eval_rows
from train.cli import main
from train.config import (
    ACTIVATIONS,
    EnvConfig,
    SACConfig,
    TrainConfig,
    dump_config,
    from_mapping,
    load_config,
    reference,
    to_dict,
)

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "sac_smoke.yaml"


def smoke_config(out: Path, *overrides: str) -> TrainConfig:
    return load_config(SMOKE, overrides, out_dir=str(out))


def write_yaml(path: Path, data: object) -> Path:
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("smoke") / "run"
    assert main([str(SMOKE), "--out", str(out), "--quiet"]) == 0
    return out


# --- a whole run -----------------------------------------------------------------------------------


def test_smoke_run_writes_every_file(smoke_run: Path) -> None:
    paths = RunPaths(smoke_run)
    for path in (paths.model, paths.config, paths.eval_csv, paths.learning_curve, paths.best_model):
        assert path.is_file(), path
    assert paths.learning_curve.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(smoke_run.rglob(".*.tmp*")), "a temporary file was left behind"
    # the resolved config reads back to the config the run was started with
    assert load_config(paths.config) == smoke_config(smoke_run)
    with paths.eval_csv.open(encoding="utf-8") as stream:
        assert stream.readline().strip().split(",") == list(EVAL_COLUMNS)
    rows = read_eval_rows(paths.eval_csv)
    assert [r.timesteps for r in rows] == [150, 300]  # eval_freq 150, total 300
    for row in rows:
        assert 1 <= row.mean_length <= 100  # a 1 s episode at 100 Hz
        assert 0 < row.tracking_rms_mm <= row.max_error_mm
        assert np.isfinite(row.mean_return)
    # checkpoints every 150 steps, the replay buffer of the latest one only
    names = sorted(p.name for p in paths.checkpoints.iterdir())
    assert names == ["sac_150_steps.zip", "sac_300_steps.zip", "sac_replay_buffer_300_steps.pkl"]


def test_smoke_model_reloads_and_predicts(smoke_run: Path) -> None:
    import gymnasium as gym

    import puma_env

    model = SAC.load(RunPaths(smoke_run).model, device="cpu")
    assert model.num_timesteps == 300
    env = gym.make(puma_env.ENV_ID, trajectory={"type": "circle", "turns": 0.2})
    obs, _ = env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (3,)
    assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1.0)
    env.step(action)


def test_tracking_error_goes_to_tensorboard(smoke_run: Path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    (events,) = (RunPaths(smoke_run).tensorboard / "SAC_1").glob("events.out.tfevents.*")
    accumulator = EventAccumulator(str(events))
    accumulator.Reload()
    logged = {e.step: e.value for e in accumulator.Scalars("eval/tracking_rms_mm")}
    rows = read_eval_rows(RunPaths(smoke_run).eval_csv)
    assert logged == pytest.approx({r.timesteps: r.tracking_rms_mm for r in rows})


def _rows_but_wall_time(path: Path) -> list[tuple]:
    """The evaluation rows bit for bit, without the wall time (which no two runs share)."""
    return [(*astuple(row)[:-1],) for row in read_eval_rows(path)]


def test_same_seed_reproduces_the_run(smoke_run: Path, tmp_path: Path) -> None:
    from train.sac import train

    result = train(smoke_config(tmp_path / "again"), verbose=0)
    assert result.num_timesteps == 300 and not result.interrupted
    again = RunPaths(tmp_path / "again")
    assert _rows_but_wall_time(again.eval_csv) == _rows_but_wall_time(RunPaths(smoke_run).eval_csv)
    first = SAC.load(RunPaths(smoke_run).model, device="cpu").policy.state_dict()
    second = SAC.load(again.model, device="cpu").policy.state_dict()
    assert all(np.array_equal(first[k].numpy(), second[k].numpy()) for k in first)


def test_subproc_and_native_envs_give_the_rows_of_dummy_envs(tmp_path: Path) -> None:
    from train.sac import train

    for kind in ("dummy", "subproc", "native"):
        config = smoke_config(tmp_path / kind, "n_envs=2", f"vec_env={kind}", "total_steps=150")
        assert train(config, verbose=0).num_timesteps == 150
    rows = _rows_but_wall_time(RunPaths(tmp_path / "dummy").eval_csv)
    assert len(rows) == 1  # the evaluation at 150 steps
    assert _rows_but_wall_time(RunPaths(tmp_path / "subproc").eval_csv) == rows
    assert _rows_but_wall_time(RunPaths(tmp_path / "native").eval_csv) == rows


def test_resume_continues_the_step_count(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main([str(SMOKE), "--out", str(out), "--set", "total_steps=200", "-q"]) == 0
    paths = RunPaths(out)
    assert SAC.load(paths.model, device="cpu").num_timesteps == 200
    assert latest_checkpoint(paths).steps == 200  # the final checkpoint, for a later --resume

    assert main([str(SMOKE), "--out", str(out), "--set", "total_steps=400", "--resume", "-q"]) == 0
    assert SAC.load(paths.model, device="cpu").num_timesteps == 400
    checkpoints = sorted(int(p.name.split("_")[1]) for p in paths.checkpoints.glob("sac_*_steps.zip"))
    assert checkpoints == [150, 200, 300, 400]  # every 150 env steps counted from 0, plus the run ends
    assert [p.name for p in paths.checkpoints.glob("*.pkl")] == ["sac_replay_buffer_400_steps.pkl"]
    assert [r.timesteps for r in read_eval_rows(paths.eval_csv)] == [150, 300]
    assert [p.name for p in paths.tensorboard.iterdir()] == ["SAC_1"]  # the same TensorBoard run
    assert load_config(paths.config).total_steps == 400


def test_resume_refuses_a_changed_config_and_a_fresh_run_refuses_an_old_folder(smoke_run: Path) -> None:
    from train.sac import Trainer

    with pytest.raises(ValueError, match=r"sac\.gamma \(0\.98 -> 0\.9\)"):
        Trainer(smoke_config(smoke_run, "sac.gamma=0.9"), resume=True)
    with pytest.raises(ValueError, match=r"already holds a run .*pass --resume"):
        Trainer(smoke_config(smoke_run))


def test_resume_without_checkpoint_fails(tmp_path: Path) -> None:
    from train.sac import Trainer

    with pytest.raises(ValueError, match="--resume: no checkpoint"):
        Trainer(smoke_config(tmp_path / "empty"), resume=True)


class _TerminateAt(BaseCallback):
    """Sends this process SIGTERM (what Ctrl-C does via SIGINT) at a given step count."""

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = steps

    def _on_step(self) -> bool:
        if self.num_timesteps == self.steps:
            os.kill(os.getpid(), signal.SIGTERM)
        return True


def test_interrupt_saves_a_checkpoint_with_the_step_count(tmp_path: Path) -> None:
    from train.sac import Trainer

    trainer = Trainer(smoke_config(tmp_path / "run"), verbose=0)
    trainer.callbacks.callbacks.append(_TerminateAt(120))
    trainer.callbacks.callbacks[-1].init_callback(trainer.model)
    try:
        result = trainer.run()
    finally:
        trainer.close()
    assert result.interrupted and result.num_timesteps == 120
    paths = RunPaths(tmp_path / "run")
    checkpoint = latest_checkpoint(paths)
    assert checkpoint.steps == 120 and checkpoint.replay_buffer is not None
    assert not paths.model.exists()  # the run did not finish: no final model
    assert SAC.load(checkpoint.model, device="cpu").num_timesteps == 120
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handler is restored


# --- config validation -----------------------------------------------------------------------------


def test_shipped_configs_are_valid() -> None:
    torque = load_config(ROOT / "configs" / "sac_torque.yaml")
    residual = load_config(ROOT / "configs" / "sac_residual.yaml")
    assert torque.env.action_mode == "torque" and torque.sac.gamma == 0.98
    assert residual.env.action_mode == "residual" and residual.env.payload_range == (0.0, 2.0)
    # The same SAC, except that the residual policy starts at action 0 (the base controller alone)
    # and the torque policy's learning rate decays.
    assert residual.sac.policy_kwargs.zero_initial_mean and not torque.sac.policy_kwargs.zero_initial_mean
    assert (torque.sac.learning_rate_schedule, residual.sac.learning_rate_schedule) == ("linear", "constant")
    same = dataclasses.replace(residual.sac, policy_kwargs=torque.sac.policy_kwargs, learning_rate_schedule="linear")
    assert same == torque.sac
    assert residual.env.residual_controller == "osc_observer"
    assert torque.out_dir != residual.out_dir
    for config in (torque, residual):
        assert from_mapping(TrainConfig, yaml.safe_load(dump_config(config))) == config


def test_unknown_key_names_its_path_and_the_valid_keys(tmp_path: Path) -> None:
    path = write_yaml(tmp_path / "c.yaml", {"sac": {"learning_rat": 1.0e-4}})
    valid = ", ".join(f.name for f in fields(SACConfig))
    with pytest.raises(ValueError) as error:
        load_config(path)
    assert str(error.value) == f"unknown config key 'sac.learning_rat'; valid keys at 'sac': {valid}"

    with pytest.raises(ValueError) as error:
        load_config(SMOKE, ["env.reward_weights.positon=2"])
    assert str(error.value) == (
        "unknown config key 'env.reward_weights.positon'; valid keys at 'env.reward_weights': "
        "position, position_scale, orientation, orientation_scale, effort, smoothness"
    )
    with pytest.raises(ValueError) as error:
        load_config(write_yaml(tmp_path / "top.yaml", {"total_step": 5}))
    valid_top = ", ".join(f.name for f in fields(TrainConfig))
    assert str(error.value) == f"unknown config key 'total_step'; valid keys at the top level: {valid_top}"


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("sac.batch_size=big", "sac.batch_size: expected an integer, got 'big'"),
        ("sac.batch_size=64.0", "sac.batch_size: expected an integer, got 64.0"),
        ("total_steps=-5", "total_steps: expected an integer >= 1, got -5"),
        ("sac.learning_rate=fast", "sac.learning_rate: expected a finite number, got 'fast'"),
        ("sac.gamma=1.5", "sac.gamma: expected a number in [0, 1), got 1.5"),
        ("save_replay_buffer=1", "save_replay_buffer: expected true or false, got 1"),
        ("vec_env=threads", "vec_env: expected one of 'native', 'dummy', 'subproc', got 'threads'"),
        (
            "sac.policy_kwargs.activation=sigmoid",
            "sac.policy_kwargs.activation: expected one of "
            + ", ".join(repr(a) for a in ACTIVATIONS)
            + ", got 'sigmoid'",
        ),
        ("sac.policy_kwargs.net_arch=[16,0]", "sac.policy_kwargs.net_arch: expected a non-empty list"),
        ("sac.policy_kwargs.net_arch=16", "sac.policy_kwargs.net_arch: expected a list of integers, got 16"),
        ("sac.ent_coef=auto_x", "sac.ent_coef: expected a number > 0, 'auto' or 'auto_<initial value > 0>'"),
        ("env.payload_range=[2.0,1.0]", "env.payload_range: expected a pair [low, high] with 0 <= low <= high"),
        ("env.action_mode=position", "env.action_mode: expected one of 'torque', 'residual', got 'position'"),
        ("env.trajectory=spiral", "env.trajectory: expected a preset name, one of ['circle'"),
        ("env.trajectory={type: circle, radius: -1}", "env.trajectory: trajectory type 'circle': radius"),
        ("env.reward_weights.position_scale=0", "env.reward_weights: reward weight position_scale must be > 0"),
        ("env.error_observation_gain=0", "env.error_observation_gain: expected a number > 0, got 0"),
        ("env.error_observation_gain=.nan", "env.error_observation_gain: expected a finite number, got nan"),
        ("sac.target_entropy=low", "sac.target_entropy: expected a finite number or 'auto', got 'low'"),
        ("sac.target_entropy=.inf", "sac.target_entropy: expected a finite number or a string, got inf"),
        ("sac.learning_rate_schedule=cosine", "sac.learning_rate_schedule: expected one of 'constant', 'linear', got"),
        ("env.trajectory={distribution: {speed: [0.3, 0.1]}}", "env.trajectory: speed must be a pair of finite"),
        ("env.trajectory={distribution: {sped: [0.1, 0.3]}}", "env.trajectory: unknown path distribution key(s)"),
        ("env.trajectory={distribution: {speed: [0.1, 0.3]}, radius: 1}", "env.trajectory: expected {distribution:"),
        ("sac=3", "sac: expected a mapping with keys ['learning_rate'"),
    ],
)
def test_wrong_values_are_named(override: str, message: str) -> None:
    with pytest.raises(ValueError) as error:
        load_config(SMOKE, [override])
    assert str(error.value).startswith(message), str(error.value)


def test_numeric_strings_and_overrides_are_parsed() -> None:
    overrides = ["sac.learning_rate=1e-4", "sac.policy_kwargs.net_arch=[8, 8, 8]", "env.payload_range=[0, 2]",
                 "sac.ent_coef=auto_0.1", "env.payload_range=null"]  # fmt: skip
    config = load_config(SMOKE, overrides)
    assert config.sac.learning_rate == 1e-4
    assert config.sac.policy_kwargs.net_arch == (8, 8, 8)
    assert config.sac.ent_coef == "auto_0.1"
    assert config.env.payload_range is None  # the later override wins
    assert config.sac.buffer_size == 1000  # untouched keys keep the file's value


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("sac.learning_rate", "--set expects KEY.PATH=VALUE"),
        ("=3", "--set expects KEY.PATH=VALUE"),
        ("sac..gamma=0.9", "--set expects KEY.PATH=VALUE"),
        ("total_steps.more=1", "--set total_steps.more: 'total_steps' holds 300, not a section"),
        ("sac.gamma=[0.9", "--set sac.gamma: the value '[0.9' is not valid YAML"),
    ],
)
def test_bad_override_syntax(override: str, message: str) -> None:
    with pytest.raises(ValueError) as error:
        load_config(SMOKE, [override])
    assert str(error.value).startswith(message), str(error.value)


def test_frozen_configs_validate_when_built_directly() -> None:
    with pytest.raises(ValueError, match=r"^tau: expected a number in \(0, 1\], got 0.0$"):
        SACConfig(tau=0.0)
    with pytest.raises(ValueError, match=r"^frame_skip: expected an integer >= 1, got 0$"):
        EnvConfig(frame_skip=0)
    config = TrainConfig()
    with pytest.raises(AttributeError):
        config.seed = 1  # type: ignore[misc]
    assert replace(config, seed=3).seed == 3


# --- the CLI ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--set", "sac.learning_rat=1e-4"], "unknown config key 'sac.learning_rat'; valid keys at 'sac': "),
        (["--set", "total_steps=-1"], "total_steps: expected an integer >= 1, got -1"),
        (["--set", "nonsense"], "--set expects KEY.PATH=VALUE"),
    ],
)
def test_cli_reports_a_bad_config_in_one_line(argv, needle, capsys, tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(tmp_path / "never"), *argv])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("puma-train: error: ")
    assert needle in err and "Traceback" not in err
    assert not (tmp_path / "never").exists()  # nothing was started


def test_cli_reports_a_missing_or_broken_file(capsys, tmp_path: Path) -> None:
    for path, needle in ((tmp_path / "missing.yaml", "cannot read config file"),
                         (tmp_path / "broken.yaml", "is not valid YAML")):  # fmt: skip
        if path.name == "broken.yaml":
            path.write_text("sac: [1, 2\n", encoding="utf-8")
        with pytest.raises(SystemExit) as exit_:
            main([str(path)])
        assert exit_.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and needle in err


def test_cli_help_explains_every_key(capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    for option in ("--set", "--out", "--resume", "--check"):
        assert option in out
    for line in reference():
        assert line.split(" ")[0] in out


def test_cli_check_prints_the_resolved_config(capsys) -> None:
    assert main([str(SMOKE), "--check", "--set", "seed=7"]) == 0
    printed = yaml.safe_load(capsys.readouterr().out)
    assert printed["seed"] == 7 and printed["sac"]["policy_kwargs"]["net_arch"] == [16, 16]


# --- residual mode -----------------------------------------------------------------------------------


@pytest.mark.parametrize("base", ["osc", "osc_friction", "osc_observer"])
def test_residual_zero_action_gives_exactly_the_base_torques(base: str) -> None:
    import controllers
    from train.sac import EnvFactory

    env = EnvFactory(EnvConfig(action_mode="residual", residual_controller=base, payload_range=(0.0, 2.0)))()
    reference = controllers.make_controller(base)  # an observer's state follows the same states
    assert type(env.unwrapped.residual_controller) is type(reference)
    _, info = env.reset(seed=3)
    reference.reset(env.unwrapped.trajectory)
    for _ in range(100):
        expected = reference(info["time"], info["q"], info["dq"])
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        np.testing.assert_array_equal(info["torque"], expected)
        assert not (terminated or truncated)
    assert info["position_error"] < 0.01  # the OSC tracks, so the comparison covers real torques


@pytest.mark.parametrize("zero_mean", [True, False])
def test_zero_initial_mean_starts_the_policy_at_action_zero(tmp_path: Path, zero_mean: bool) -> None:
    from train.sac import Trainer

    trainer = Trainer(smoke_config(tmp_path / "run", f"sac.policy_kwargs.zero_initial_mean={zero_mean}"), verbose=0)
    obs = np.random.default_rng(0).normal(size=(16, *trainer.env.observation_space.shape))
    action, _ = trainer.model.predict(obs, deterministic=True)
    trainer.env.close()
    assert action.shape == (16, 3)
    if zero_mean:
        np.testing.assert_array_equal(action, 0.0)
    else:
        assert np.abs(action).max() > 1e-3  # SB3's own initialization: not zero


def test_seeds_train_one_run_per_seed_on_the_task_distribution(tmp_path: Path, capsys) -> None:
    out = tmp_path / "multi"
    overrides = ["--set", "env.trajectory=random", "--set", "env.observe_previous_action=true",
                 "--set", "total_steps=200", "--set", "eval_freq=100"]  # fmt: skip
    assert main([str(SMOKE), "--out", str(out), *overrides, "--seeds", "3", "4", "--jobs", "2"]) == 0
    for seed in (3, 4):
        paths = RunPaths(out / f"seed_{seed}")
        assert paths.model.is_file() and (paths.root / "train.log").is_file()
        assert load_config(paths.config).seed == seed
        rows = read_eval_rows(paths.eval_csv)
        assert [r.timesteps for r in rows] == [100, 200] and all(math.isfinite(r.wall_s) for r in rows)
    first = read_eval_rows(RunPaths(out / "seed_3").eval_csv)
    assert first[0].mean_return != read_eval_rows(RunPaths(out / "seed_4").eval_csv)[0].mean_return
    assert "seed 4 done" in capsys.readouterr().out


@pytest.mark.parametrize("schedule", ["constant", "linear"])
def test_the_learning_rate_schedule_is_sb3s_over_the_run(tmp_path: Path, schedule: str) -> None:
    from train.sac import train

    config = smoke_config(tmp_path / schedule, f"sac.learning_rate_schedule={schedule}", "sac.learning_rate=1e-3")
    result = train(replace(config, progress_bar=False), verbose=0)
    model = SAC.load(RunPaths(tmp_path / schedule).model, device="cpu")
    rates = [model.lr_schedule(p) for p in (1.0, 0.5, 0.0)]
    expected = [1e-3, 1e-3, 1e-3] if schedule == "constant" else [1e-3, 5e-4, 0.0]
    np.testing.assert_allclose(rates, expected, rtol=1e-12, atol=1e-15)
    assert result.num_timesteps == config.total_steps
    last = model.actor.optimizer.param_groups[0]["lr"]  # the rate of the run's last gradient step
    if schedule == "constant":
        assert last == 1e-3
    else:
        assert 0.0 <= last <= 1e-3 * 2 / config.total_steps  # decayed to (about) 0 at the end


@pytest.mark.parametrize(("value", "expected"), [("auto", -3.0), ("-9", -9.0)])
def test_the_target_entropy_reaches_sb3(tmp_path: Path, value: str, expected: float) -> None:
    from train.sac import train

    config = smoke_config(tmp_path / value, f"sac.target_entropy={value}")
    train(replace(config, progress_bar=False), verbose=0)
    model = SAC.load(RunPaths(tmp_path / value).model, device="cpu")
    assert model.target_entropy == expected  # "auto" is SB3's minus the action size


def test_a_distribution_config_trains_on_its_own_ranges(tmp_path: Path) -> None:
    from puma_env.trajectories.sampler import PathDistribution
    from train.sac import Trainer

    override = "env.trajectory={distribution: {speed: [0.28, 0.3], weights: [1, 0, 0, 0]}}"
    config = smoke_config(tmp_path / "dist", override)
    assert config.env.trajectory == {"distribution": {"speed": [0.28, 0.3], "weights": [1, 0, 0, 0]}}
    assert load_config(write_yaml(tmp_path / "c.yaml", to_dict(config))).env == config.env  # a round trip
    trainer = Trainer(config, verbose=0)
    try:
        env = trainer.eval_env.envs[0].unwrapped
        assert env.core.samplers[0].dist == PathDistribution(speed=(0.28, 0.3), weights=(1, 0, 0, 0))
        for seed in range(3):  # every episode a circle at the config's speed
            env.reset(seed=seed)
            trajectory = env.trajectory
            speed = np.linalg.norm(trajectory.sample(trajectory.duration / 2)[1][:2])
            assert 0.28 - 1e-9 <= speed <= 0.3 + 1e-9
    finally:
        trainer.close()


@pytest.mark.parametrize("seeds", [["1", "1"], ["-1"]])
def test_bad_seeds_are_rejected(tmp_path: Path, seeds, capsys) -> None:
    with pytest.raises(SystemExit) as error:
        main([str(SMOKE), "--out", str(tmp_path / "x"), "--seeds", *seeds])
    assert error.value.code == 2 and "--seeds must" in capsys.readouterr().err


def test_max_minutes_ends_the_run_as_finished(tmp_path: Path) -> None:
    from train.sac import train

    config = replace(load_config(SMOKE, out_dir=str(tmp_path / "short")), max_minutes=1e-6, progress_bar=False)
    result = train(config, verbose=0)
    assert result.time_limited and not result.interrupted and result.num_timesteps < config.total_steps
    assert RunPaths(tmp_path / "short").model.is_file()
    with pytest.raises(ValueError, match="max_minutes: expected a number > 0 or null"):
        replace(config, max_minutes=0.0)
