"""RL Zoo: PumaTrack-v0 trains through rl_zoo3 with the hyperparameter files of configs/zoo/, the
result is scored by puma-eval --policy, and tuning workers share one Optuna study.

Tiny budgets (a hundred or two steps, 50 of them learning, small nets): these check the plumbing,
not what is learned.
rl_zoo3 runs inside the test's process where it can: a fresh interpreter costs about 6 s of imports
(torch, SB3, rl_zoo3), more than the training. Only the check of workers running at once starts
processes, and only on a database server: SQLite allows one writer at a time, and two workers at
once on one file are Optuna's known "database is locked" failure.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from puma_env.resources import configs_dir
from train.evaluation import cli as evaluate

pytest.importorskip("rl_zoo3", reason="RL Zoo is an extra: pip install 'puma-env[zoo]'")
optuna = pytest.importorskip("optuna")

REPO = Path(__file__).resolve().parents[1]
ZOO = configs_dir() / "zoo"
ENV = ["--env", "PumaTrack-v0", "--gym-packages", "puma_env", "--env-kwargs", "trajectory:'circle'"]  # C1: 500 steps
ENV += ["--device", "cpu", "--num-threads", "1"]
SMALL = ["-params", "learning_starts:50", "buffer_size:1000", "batch_size:32", "policy_kwargs:dict(net_arch=[16])"]
# One trial of 200 steps, 50 of them gradient steps, and one evaluation episode: the plumbing, fast.
TUNE = ["--algo", "sac", "-conf", str(ZOO / "sac.yml"), "-optimize", "--n-trials", "1", "-n", "200"]
TUNE += ["--n-evaluations", "1", "--eval-episodes", "1", "--no-optim-plots", "-params", "learning_starts:150"]
TUNE += ["--verbose", "0"]


def zoo_here(*argv: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """``python -m rl_zoo3.train`` on PumaTrack-v0, run in this process (it reads sys.argv)."""
    from rl_zoo3.train import train

    monkeypatch.setattr(sys, "argv", ["rl_zoo3.train", *ENV, *argv])
    train()


def zoo_process(*argv: str) -> subprocess.Popen:
    """The same in a process of its own, from the package."""
    env = {**os.environ, "PYTHONPATH": str(REPO), "MUJOCO_GL": "egl"}
    cmd = [sys.executable, "-m", "rl_zoo3.train", *ENV, *argv]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def finish(proc: subprocess.Popen) -> str:
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, out[-3000:]
    return out


@pytest.mark.parametrize("algo", ["sac", "tqc", "ppo"])
def test_zoo_file_is_rl_zoos_format_for_the_env(algo):
    hyperparams = yaml.safe_load((ZOO / f"{algo}.yml").read_text())
    assert list(hyperparams) == ["PumaTrack-v0"]
    assert hyperparams["PumaTrack-v0"]["policy"] == "MlpPolicy"


SAME_AS_PUMA_TRAIN = {  # the keys each zoo file shares with its puma-train config's section
    "sac": ("buffer_size", "learning_starts", "batch_size", "tau", "gamma", "train_freq", "gradient_steps", "ent_coef"),
    "ppo": ("n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range", "ent_coef", "vf_coef",
            "max_grad_norm"),
}  # fmt: skip


@pytest.mark.parametrize(("algo", "config"), [("sac", "sac_torque"), ("tqc", "sac_torque"), ("ppo", "ppo_torque")])
def test_a_zoo_file_has_the_hyperparameters_of_its_puma_train_config(algo, config):
    from torch import nn

    from train.training.config import load_config
    from train.training.models import ACTIVATION_FUNCTIONS

    zoo = yaml.safe_load((ZOO / f"{algo}.yml").read_text())["PumaTrack-v0"]
    train = load_config(configs_dir() / f"{config}.yaml")
    section = train.ppo if algo == "ppo" else train.sac
    assert zoo.get("n_envs", 1) == train.n_envs  # RL Zoo's default is one env
    for key in SAME_AS_PUMA_TRAIN["ppo" if algo == "ppo" else "sac"]:
        assert zoo[key] == getattr(section, key), key
    policy = eval(zoo["policy_kwargs"], {"nn": nn})  # as RL Zoo reads it
    assert policy["net_arch"] == list(section.policy_kwargs.net_arch)
    sb3_default = nn.Tanh if algo == "ppo" else nn.ReLU  # ActorCriticPolicy's; SAC's and TQC's actors'
    assert policy.get("activation_fn", sb3_default) is ACTIVATION_FUNCTIONS[section.policy_kwargs.activation]
    if algo == "ppo":
        assert policy["log_std_init"] == section.log_std_init


@pytest.mark.parametrize("algo", ["sac", "tqc"])
def test_a_hundred_steps_through_rl_zoo_then_puma_eval(algo, tmp_path, capsys, monkeypatch):
    logs = tmp_path / "logs"
    train = ["--algo", algo, "-conf", str(ZOO / f"{algo}.yml"), "-n", "100", "--eval-freq", "-1", "--seed", "0"]
    zoo_here(*train, *SMALL, "-f", str(logs), monkeypatch=monkeypatch)
    model = logs / algo / "PumaTrack-v0_1" / "PumaTrack-v0.zip"
    assert model.is_file(), capsys.readouterr().out[-2000:]
    capsys.readouterr()  # rl_zoo3's log, before puma-eval's JSON
    argv = ["--controllers", "osc", "--policy", str(model), "--scenarios", "circle", "--json", "--no-figures"]
    assert evaluate.main([*argv, "--no-progress", "--out", str(tmp_path / "eval")]) == 0
    records = json.loads(capsys.readouterr().out)
    assert [r["controller"] for r in records] == ["osc", "PumaTrack-v0_1"]
    assert records[1]["steps"] >= 1  # an untrained policy may leave the path and end early


def test_ppo_through_rl_zoo_with_normalization_is_scored_on_normalized_observations(tmp_path, capsys, monkeypatch):
    """RL Zoo saves a normalized PPO's statistics in PumaTrack-v0/vecnormalize.pkl; puma-eval --policy
    finds them there and the policy acts on normalized observations."""
    from train.algorithms import NormalizedPolicy
    from train.evaluation.specs import load_policy, policy_spec

    logs = tmp_path / "logs"
    small = [
        "-params",
        "n_envs:2",
        "n_steps:32",
        "batch_size:32",
        "normalize:True",
        "policy_kwargs:dict(net_arch=[16])",
    ]
    train = ["--algo", "ppo", "-conf", str(ZOO / "ppo.yml"), "-n", "64", "--eval-freq", "-1", "--seed", "0"]
    zoo_here(*train, *small, "-f", str(logs), monkeypatch=monkeypatch)
    run = logs / "ppo" / "PumaTrack-v0_1"
    assert (run / "PumaTrack-v0" / "vecnormalize.pkl").is_file(), capsys.readouterr().out[-2000:]
    spec = policy_spec(run / "PumaTrack-v0.zip")
    assert spec.algorithm == "ppo" and isinstance(load_policy(spec), NormalizedPolicy)
    capsys.readouterr()
    argv = ["--controllers", "osc", "--policy", str(run / "PumaTrack-v0.zip"), "--scenarios", "circle", "--json"]
    assert evaluate.main([*argv, "--no-figures", "--no-progress", "--out", str(tmp_path / "eval")]) == 0
    records = json.loads(capsys.readouterr().out)
    assert [r["controller"] for r in records] == ["osc", "PumaTrack-v0_1"]


def create_the_study(storage: str, study: str) -> None:
    """As ``optuna create-study --skip-if-exists``: safe to repeat, and to race a worker (each worker
    creates the study too, loading it when it exists)."""
    optuna.create_study(storage=storage, study_name=study, direction="maximize", load_if_exists=True)


def check_the_shared_study(storage: str, study: str, logs: list[Path]) -> None:
    """Both workers' trials are in the study, complete, and each worker wrote its report."""
    trials = optuna.load_study(study_name=study, storage=storage).trials
    assert sorted(t.number for t in trials) == [0, 1]
    assert all(t.state == optuna.trial.TrialState.COMPLETE and t.value is not None for t in trials)
    for folder in logs:  # pandas wrote each report (one folder per worker: the name holds only the second)
        assert len(list((folder / "sac").glob("report_PumaTrack-v0_*.csv"))) == 1, folder


def test_two_tuning_workers_take_turns_on_one_sqlite_study(tmp_path, monkeypatch):
    """The one-machine form: a second worker joins the study the first left, and numbers its trial on."""
    # A writer waits up to 60 s for SQLite's lock instead of failing at once (SQLAlchemy hands the
    # query's timeout to sqlite3.connect).
    storage = f"sqlite:///{tmp_path / 'puma.db'}?timeout=60"
    create_the_study(storage, "puma")
    logs = [tmp_path / f"logs-{seed}" for seed in (1, 2)]
    for seed, folder in zip((1, 2), logs, strict=True):
        tune = [*TUNE, "--storage", storage, "--study-name", "puma", "--seed", str(seed), "-f", str(folder)]
        zoo_here(*tune, monkeypatch=monkeypatch)
    check_the_shared_study(storage, "puma", logs)


@pytest.mark.slow  # needs a database server
@pytest.mark.skipif(
    not os.environ.get("PUMA_ENV_TEST_STORAGE"),
    reason="set PUMA_ENV_TEST_STORAGE to a database URL (e.g. postgresql+psycopg2://user@host/db) to tune on it",
)
def test_two_tuning_workers_at_once_share_one_database_study(tmp_path):
    """The many-machine form: two worker processes at once on a shared database server (a fresh
    study, deleted after)."""
    storage = os.environ["PUMA_ENV_TEST_STORAGE"]
    study = f"puma-test-{os.getpid()}-{tmp_path.name}"
    logs = [tmp_path / f"logs-{seed}" for seed in (1, 2)]
    try:
        create_the_study(storage, study)
        tune = [*TUNE, "--storage", storage, "--study-name", study]
        workers = [zoo_process(*tune, "--seed", str(s), "-f", str(f)) for s, f in zip((1, 2), logs, strict=True)]
        for worker in workers:
            finish(worker)
        check_the_shared_study(storage, study, logs)
    finally:
        optuna.delete_study(study_name=study, storage=storage)
