"""RL Zoo: PumaTrack-v0 trains through rl_zoo3 with the hyperparameter files of configs/zoo/, the
result is scored by puma-eval --sac, and two tuning workers share one SQLite Optuna study.

Tiny budgets (a few hundred steps, small nets): these check the plumbing, not what is learned.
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
SMALL = ["-params", "learning_starts:50", "buffer_size:1000", "batch_size:32", "policy_kwargs:dict(net_arch=[16])"]


def zoo(*argv: str, cwd: Path) -> subprocess.Popen:
    """``python -m rl_zoo3.train`` on PumaTrack-v0 (C1: 500-step episodes), from the package."""
    env = {**os.environ, "PYTHONPATH": str(REPO), "MUJOCO_GL": "egl"}
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--env", "PumaTrack-v0", "--gym-packages", "puma_env"]
    cmd += [*argv, "--env-kwargs", "trajectory:'circle'", "-f", "logs", "--device", "cpu", "--num-threads", "1"]
    return subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def finish(proc: subprocess.Popen) -> str:
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, out[-3000:]
    return out


@pytest.mark.parametrize("algo", ["sac", "tqc"])
def test_zoo_file_is_rl_zoos_format_for_the_env(algo):
    hyperparams = yaml.safe_load((ZOO / f"{algo}.yml").read_text())
    assert list(hyperparams) == ["PumaTrack-v0"]
    assert hyperparams["PumaTrack-v0"]["policy"] == "MlpPolicy"


@pytest.mark.parametrize("algo", ["sac", "tqc"])
def test_a_few_hundred_steps_through_rl_zoo_then_puma_eval(algo, tmp_path, capsys):
    train = ["--algo", algo, "-conf", str(ZOO / f"{algo}.yml"), "-n", "300", "--eval-freq", "-1", "--seed", "0"]
    out = finish(zoo(*train, *SMALL, cwd=tmp_path))
    model = tmp_path / "logs" / algo / "PumaTrack-v0_1" / "PumaTrack-v0.zip"
    assert model.is_file(), out[-2000:]
    argv = ["--controllers", "osc", "--sac", str(model), "--scenarios", "circle", "--json", "--no-figures"]
    assert evaluate.main([*argv, "--no-progress", "--out", str(tmp_path / "eval")]) == 0
    records = json.loads(capsys.readouterr().out)
    assert [r["controller"] for r in records] == ["osc", "PumaTrack-v0_1"]
    assert records[1]["steps"] >= 1  # an untrained policy may leave the path and end early


def two_workers_share_one_study(storage: str, study: str, cwd: Path) -> None:
    """Create the study, then run two one-trial tuning workers at once on it; both must finish."""
    create = ["optuna", "create-study", "--storage", storage, "--study-name", study, "--direction", "maximize"]
    subprocess.run([Path(sys.executable).parent / create[0], *create[1:]], check=True, capture_output=True)
    tune = ["--algo", "sac", "-conf", str(ZOO / "sac.yml"), "-optimize", "--storage", storage, "--study-name", study]
    tune += ["--n-trials", "1", "-n", "200", "--n-evaluations", "1", "--eval-episodes", "1", "--no-optim-plots"]
    tune += ["-params", "learning_starts:150", "--verbose", "0"]  # 50 gradient steps: the plumbing, fast
    workers = [zoo(*tune, "--seed", str(seed), cwd=cwd) for seed in (1, 2)]  # both at once
    for worker in workers:
        finish(worker)
    trials = optuna.load_study(study_name=study, storage=storage).trials
    assert sorted(t.number for t in trials) == [0, 1]
    assert all(t.state == optuna.trial.TrialState.COMPLETE and t.value is not None for t in trials)
    assert len(list((cwd / "logs" / "sac").glob("report_PumaTrack-v0_*.csv"))) == 2  # pandas wrote each report


def test_two_tuning_workers_share_one_sqlite_study(tmp_path):
    two_workers_share_one_study(f"sqlite:///{tmp_path / 'puma.db'}", "puma", tmp_path)


@pytest.mark.skipif(
    not os.environ.get("PUMA_ENV_TEST_STORAGE"),
    reason="set PUMA_ENV_TEST_STORAGE to a database URL (e.g. postgresql+psycopg2://user@host/db) to tune on it",
)
def test_two_tuning_workers_share_one_database_study(tmp_path):
    """The many-machine form: the same workers on a shared database server (a fresh study, deleted after)."""
    storage = os.environ["PUMA_ENV_TEST_STORAGE"]
    study = f"puma-test-{os.getpid()}-{tmp_path.name}"
    try:
        two_workers_share_one_study(storage, study, tmp_path)
    finally:
        optuna.delete_study(study_name=study, storage=storage)
