"""puma-train: smoke run, reload, reproducibility, resume, interrupt, residual mode, seeds, schedules.

Every run here uses configs/sac_smoke.yaml (1 s episodes, [16, 16] networks), most of them cut to
train_helpers.TINY (40 env steps, an evaluation and a checkpoint every 20).
"""

from __future__ import annotations

import math
import os
import signal
from dataclasses import astuple, replace
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback
from train_helpers import NO_EVAL, SMOKE, TINY, set_args, smoke_config, tiny_config, write_yaml

from train.training.artifacts import EVAL_COLUMNS, RunPaths, latest_checkpoint, read_eval_rows
from train.training.cli import main
from train.training.config import EnvConfig, load_config, to_dict


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("smoke") / "run"
    assert main([str(SMOKE), "--out", str(out), *set_args(*TINY), "--quiet"]) == 0
    return out


# --- a whole run -----------------------------------------------------------------------------------


def test_smoke_run_writes_every_file(smoke_run: Path) -> None:
    paths = RunPaths(smoke_run)
    for path in (paths.model, paths.config, paths.eval_csv, paths.learning_curve, paths.best_model):
        assert path.is_file(), path
    assert paths.learning_curve.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(smoke_run.rglob(".*.tmp*")), "a temporary file was left behind"
    # the resolved config reads back to the config the run was started with
    assert load_config(paths.config) == tiny_config(smoke_run)
    with paths.eval_csv.open(encoding="utf-8") as stream:
        assert stream.readline().strip().split(",") == list(EVAL_COLUMNS)
    rows = read_eval_rows(paths.eval_csv)
    assert [r.timesteps for r in rows] == [20, 40]  # eval_freq 20, total 40
    for row in rows:
        assert 1 <= row.mean_length <= 100  # a 1 s episode at 100 Hz
        assert 0 < row.tracking_rms_mm <= row.max_error_mm
        assert np.isfinite(row.mean_return)
    # checkpoints every 20 steps, the replay buffer of the latest one only
    names = sorted(p.name for p in paths.checkpoints.iterdir())
    assert names == ["sac_20_steps.zip", "sac_40_steps.zip", "sac_replay_buffer_40_steps.pkl"]


def test_smoke_model_reloads_and_predicts(smoke_run: Path) -> None:
    import gymnasium as gym

    import puma_env

    model = SAC.load(RunPaths(smoke_run).model, device="cpu")
    assert model.num_timesteps == 40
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
    from train.training.sac import train

    result = train(tiny_config(tmp_path / "again"), verbose=0)
    assert result.num_timesteps == 40 and not result.interrupted
    again = RunPaths(tmp_path / "again")
    assert _rows_but_wall_time(again.eval_csv) == _rows_but_wall_time(RunPaths(smoke_run).eval_csv)
    first = SAC.load(RunPaths(smoke_run).model, device="cpu").policy.state_dict()
    second = SAC.load(again.model, device="cpu").policy.state_dict()
    assert all(np.array_equal(first[k].numpy(), second[k].numpy()) for k in first)


def test_subproc_and_native_envs_give_the_rows_of_dummy_envs(tmp_path: Path) -> None:
    from train.training.sac import train

    for kind in ("dummy", "subproc", "native"):
        config = tiny_config(tmp_path / kind, "n_envs=2", f"vec_env={kind}", "eval_freq=40")
        assert train(config, verbose=0).num_timesteps == 40
    rows = _rows_but_wall_time(RunPaths(tmp_path / "dummy").eval_csv)
    assert len(rows) == 1  # the evaluation at 40 steps
    assert _rows_but_wall_time(RunPaths(tmp_path / "subproc").eval_csv) == rows
    assert _rows_but_wall_time(RunPaths(tmp_path / "native").eval_csv) == rows


def test_resume_continues_the_step_count(tmp_path: Path) -> None:
    out = tmp_path / "run"
    tiny = set_args(*TINY, "checkpoint_freq=25", "eval_freq=50")
    assert main([str(SMOKE), "--out", str(out), *tiny, "--set", "total_steps=60", "-q"]) == 0
    paths = RunPaths(out)
    assert SAC.load(paths.model, device="cpu").num_timesteps == 60
    assert latest_checkpoint(paths).steps == 60  # the final checkpoint, for a later --resume

    assert main([str(SMOKE), "--out", str(out), *tiny, "--set", "total_steps=100", "--resume", "-q"]) == 0
    assert SAC.load(paths.model, device="cpu").num_timesteps == 100
    checkpoints = sorted(int(p.name.split("_")[1]) for p in paths.checkpoints.glob("sac_*_steps.zip"))
    assert checkpoints == [25, 50, 60, 75, 100]  # every 25 env steps counted from 0, plus the run ends
    assert [p.name for p in paths.checkpoints.glob("*.pkl")] == ["sac_replay_buffer_100_steps.pkl"]
    assert [r.timesteps for r in read_eval_rows(paths.eval_csv)] == [50, 100]
    assert [p.name for p in paths.tensorboard.iterdir()] == ["SAC_1"]  # the same TensorBoard run
    assert load_config(paths.config).total_steps == 100


def test_a_resume_without_a_replay_buffer_says_it_learns_from_an_empty_one(tmp_path: Path, capsys) -> None:
    out, tiny = tmp_path / "run", set_args(*TINY, "save_replay_buffer=false", "eval_freq=60")  # one evaluation
    assert main([str(SMOKE), "--out", str(out), *tiny, "--set", "total_steps=60", "-q"]) == 0
    capsys.readouterr()
    assert main([str(SMOKE), "--out", str(out), *tiny, "--set", "total_steps=80", "--resume", "-q"]) == 0
    assert "the checkpoint has no replay buffer (save_replay_buffer: false)" in capsys.readouterr().err


def test_resume_refuses_a_changed_config_and_a_fresh_run_refuses_an_old_folder(smoke_run: Path, capsys) -> None:
    from train.training.sac import Trainer

    with pytest.raises(ValueError, match=r"sac\.gamma \(0\.98 -> 0\.9\)"):
        Trainer(tiny_config(smoke_run, "sac.gamma=0.9"), resume=True)
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(smoke_run), "--resume", "--set", "n_envs=2", "-q"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "the config differs from the run in" in err and " in n_envs (1 -> 2); " in err and "Traceback" not in err
    with pytest.raises(ValueError, match=r"already holds a run .*pass --resume"):
        Trainer(tiny_config(smoke_run))


def test_resume_without_checkpoint_fails(tmp_path: Path) -> None:
    from train.training.sac import Trainer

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


def test_interrupt_saves_a_checkpoint_and_the_model_with_the_step_count(tmp_path: Path) -> None:
    from train.training.sac import Trainer

    trainer = Trainer(tiny_config(tmp_path / "run", NO_EVAL), verbose=0)
    trainer.callbacks.callbacks.append(_TerminateAt(30))
    trainer.callbacks.callbacks[-1].init_callback(trainer.model)
    try:
        result = trainer.run()
    finally:
        trainer.close()
    assert result.interrupted and result.num_timesteps == 30
    paths = RunPaths(tmp_path / "run")
    checkpoint = latest_checkpoint(paths)
    assert checkpoint.steps == 30 and checkpoint.replay_buffer is not None
    assert SAC.load(checkpoint.model, device="cpu").num_timesteps == 30
    assert SAC.load(paths.model, device="cpu").num_timesteps == 30  # the model as it stopped, at the top
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handler is restored


def test_the_env_section_reaches_the_env_sensors_and_plant_ranges_included() -> None:
    from train.training.sac import EnvFactory, make_vec_env

    env_config = EnvConfig(
        sensors="encoders+tracker", robot_model="pumasim", inertia_scale_range=(0.8, 1.2), payload_range=(0.0, 1.0)
    )
    env = EnvFactory(env_config)().unwrapped
    assert (env.sensors, env.robot_model, env.inertia_scale_range) == ("encoders+tracker", "pumasim", (0.8, 1.2))
    _, info = env.reset(seed=0)
    assert 0.8 <= info["inertia_scale"] <= 1.2 and 0.0 <= info["payload"] <= 1.0
    vec = make_vec_env(replace(load_config(SMOKE), env=env_config, n_envs=2, vec_env="native"))
    try:
        assert vec.venv.venv.options == env.options  # VecMonitor over PumaTrackSB3VecEnv over the vector env
    finally:
        vec.close()


@pytest.mark.parametrize("mode", ["torque", "residual"])
def test_the_validation_batch_plays_the_episodes_one_env_plays_in_turn(mode: str) -> None:
    import puma_env
    from train.training.sac import EnvFactory, env_kwargs
    from train.training.validation_env import ValidationVecEnv

    env_config = EnvConfig(trajectory="random", payload_range=(0.0, 1.5), friction_scale_range=(1.0, 1.5),
                           action_mode=mode, residual_controller="osc_observer")  # fmt: skip
    one = EnvFactory(env_config)().unwrapped
    batch = ValidationVecEnv(4, env_kwargs(env_config), env_kwargs(env_config))
    try:
        batch.seed(900_002)
        obs = batch.reset()
        one.reset(seed=900_002)
        for i in range(4):  # episode i of the one env is env i of the batch: path, plant, start
            if i:
                one.reset()
            assert batch.core.trajectories[i] == one.trajectory
            assert (batch.core.payload[i], batch.core.friction_scale[i]) == (
                one.core.payload[0],
                one.core.friction_scale[0],
            )
            np.testing.assert_array_equal(batch.core.plants.state[i], one.core.plants.state[0])
        assert obs.shape == (4, puma_env.observation.OBS_SIZE)
    finally:
        batch.close()
        one.close()


# --- residual mode -----------------------------------------------------------------------------------


def step_with_zero_residual(env_config: EnvConfig, reference, steps: int) -> tuple[dict, bool]:
    """Step the training env of ``env_config`` with residual 0 beside ``reference`` on its path,
    asserting at each step that the env applied exactly the reference's torque; returns the last
    info and whether an episode ended."""
    from train.training.sac import EnvFactory

    env = EnvFactory(env_config)()
    assert type(env.unwrapped.residual_controller) is type(reference)
    _, info = env.reset(seed=3)
    reference.reset(env.unwrapped.trajectory)
    ended = False
    for _ in range(steps):
        expected = reference(info["time"], info["q"], info["dq"])
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        np.testing.assert_array_equal(info["torque"], expected)
        ended = ended or terminated or truncated
    return info, ended


@pytest.mark.parametrize("base", ["osc", "osc_friction", "osc_observer"])
def test_residual_zero_action_gives_exactly_the_base_torques(base: str) -> None:
    import controllers

    config = EnvConfig(action_mode="residual", residual_controller=base, payload_range=(0.0, 2.0))
    # An observer's state follows the same states.
    info, ended = step_with_zero_residual(config, controllers.make_controller(base), 100)
    assert not ended
    assert info["position_error"] < 0.01  # the OSC tracks, so the comparison covers real torques


def test_a_residual_base_believes_the_robot_model_the_env_is_told() -> None:
    """With ``robot_model: pumasim`` the base the policy trains on is the one puma-eval scores it on."""
    import controllers

    config = EnvConfig(action_mode="residual", residual_controller="osc", robot_model="pumasim")
    step_with_zero_residual(config, controllers.make_controller("osc", model="pumasim"), 5)


@pytest.mark.parametrize("zero_mean", [True, False])
def test_zero_initial_mean_starts_the_policy_at_action_zero(tmp_path: Path, zero_mean: bool) -> None:
    from train.training.sac import Trainer

    trainer = Trainer(smoke_config(tmp_path / "run", f"sac.policy_kwargs.zero_initial_mean={zero_mean}"), verbose=0)
    obs = np.random.default_rng(0).normal(size=(16, *trainer.env.observation_space.shape))
    action, _ = trainer.model.predict(obs, deterministic=True)
    trainer.close()
    assert action.shape == (16, 3)
    if zero_mean:
        np.testing.assert_array_equal(action, 0.0)
    else:
        assert np.abs(action).max() > 1e-3  # SB3's own initialization: not zero


def test_seeds_train_one_run_per_seed_on_the_task_distribution(tmp_path: Path, capsys) -> None:
    out = tmp_path / "multi"
    overrides = ["--set", "env.trajectory=random", "--set", "env.observe_previous_action=true",
                 *set_args(*TINY, "eval_freq=40")]  # fmt: skip
    assert main([str(SMOKE), "--out", str(out), *overrides, "--seeds", "3", "4", "--jobs", "2"]) == 0
    for seed in (3, 4):
        paths = RunPaths(out / f"seed_{seed}")
        assert paths.model.is_file() and (paths.root / "train.log").is_file()
        assert load_config(paths.config).seed == seed
        rows = read_eval_rows(paths.eval_csv)
        assert [r.timesteps for r in rows] == [40] and all(math.isfinite(r.wall_s) for r in rows)  # the file: 150
    first = read_eval_rows(RunPaths(out / "seed_3").eval_csv)
    assert first[0].mean_return != read_eval_rows(RunPaths(out / "seed_4").eval_csv)[0].mean_return
    assert "seed 4 done" in capsys.readouterr().out


@pytest.mark.parametrize("schedule", ["constant", "linear"])
def test_the_learning_rate_schedule_is_sb3s_over_the_run(tmp_path: Path, schedule: str) -> None:
    from train.training.sac import train

    overrides = (f"sac.learning_rate_schedule={schedule}", "sac.learning_rate=1e-3", NO_EVAL)
    config = tiny_config(tmp_path / schedule, *overrides)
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
    from train.training.artifacts import save_model
    from train.training.sac import Trainer

    trainer = Trainer(smoke_config(tmp_path / value, f"sac.target_entropy={value}"), verbose=0)
    try:
        assert trainer.model.target_entropy == expected  # "auto" is SB3's minus the action size
        save_model(trainer.model, tmp_path / "model.zip")  # as a run saves it
    finally:
        trainer.close()
    assert SAC.load(tmp_path / "model.zip", device="cpu").target_entropy == expected


def test_a_distribution_config_trains_on_its_own_ranges(tmp_path: Path) -> None:
    from puma_env.trajectories.sampler import PathDistribution
    from train.training.sac import Trainer

    override = "env.trajectory={distribution: {speed: [0.28, 0.3], weights: [1, 0, 0, 0]}}"
    config = smoke_config(tmp_path / "dist", override)
    assert config.env.trajectory == {"distribution": {"speed": [0.28, 0.3], "weights": [1, 0, 0, 0]}}
    assert load_config(write_yaml(tmp_path / "c.yaml", to_dict(config))).env == config.env  # a round trip
    trainer = Trainer(config, verbose=0)
    try:
        vector = trainer.eval_env.venv.venv  # VecMonitor over the validation batch over its vector env
        assert vector.core.samplers[0].dist == PathDistribution(speed=(0.28, 0.3), weights=(1, 0, 0, 0))
        vector.reset(seed=0)
        for trajectory in vector.core.trajectories:  # every episode a circle at the config's speed
            speed = np.linalg.norm(trajectory.sample(trajectory.duration / 2)[1][:2])
            assert 0.28 - 1e-9 <= speed <= 0.3 + 1e-9
    finally:
        trainer.close()


@pytest.mark.parametrize(
    ("seeds", "message"),
    [(["1", "1"], "--seeds must not repeat a seed, got [1, 1]"),
     (["-1"], "--seeds must each be a whole number >= 0, got [-1]")],
)  # fmt: skip
def test_bad_seeds_are_rejected(tmp_path: Path, seeds, message, capsys) -> None:
    with pytest.raises(SystemExit) as error:
        main([str(SMOKE), "--out", str(tmp_path / "x"), "--seeds", *seeds])
    assert error.value.code == 2 and capsys.readouterr().err == f"puma-train: error: {message}\n"


def test_max_minutes_ends_the_run_as_finished(tmp_path: Path) -> None:
    from train.training.sac import train

    config = replace(load_config(SMOKE, out_dir=str(tmp_path / "short")), max_minutes=1e-6, progress_bar=False)
    result = train(config, verbose=0)
    assert result.time_limited and not result.interrupted and result.num_timesteps < config.total_steps
    assert RunPaths(tmp_path / "short").model.is_file()
    with pytest.raises(ValueError, match=r"^max_minutes must be a finite number > 0 or null, got 0.0$"):
        replace(config, max_minutes=0.0)
