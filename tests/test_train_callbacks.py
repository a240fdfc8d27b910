"""puma-train's callbacks on their own: which evaluation is a new best (and rewrites
best/best_model.zip), the best a resumed run starts from, and the wall-time limit's minutes.

The evaluation callback runs on the model and folder of a prepared (untrained) smoke run; SB3's
``evaluate_policy`` is replaced by one that plays a scripted return, so each row's return is chosen.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path

import pytest
from stable_baselines3.common import callbacks as sb3_callbacks
from stable_baselines3.common.logger import Logger
from train_helpers import smoke_config

from train.training import callbacks
from train.training.artifacts import EvalRow, RunPaths, append_eval_row
from train.training.callbacks import TrackingEvalCallback, WallTimeLimit

UNTOUCHED = b"the best model before this evaluation"


@pytest.fixture
def trainer(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[object]:
    from train.training.sac import Trainer

    monkeypatch.setattr(callbacks, "plot_learning_curve", lambda rows, path: None)  # not what is tested here
    trainer = Trainer(smoke_config(tmp_path / "run"), verbose=0)
    trainer.model.set_logger(Logger(None, []))  # what learn() would set up
    try:
        yield trainer
    finally:
        trainer.close()


def evaluate(trainer, returns: Sequence[float], monkeypatch: pytest.MonkeyPatch, capsys) -> list[tuple[bool, bool]]:
    """Evaluate once per return of ``returns`` (every 20 steps, one 1-step episode each) with the
    evaluation callback of a run in ``trainer``'s folder; per evaluation, whether it printed
    "(new best)" and whether it rewrote best/best_model.zip."""
    scripted = iter(returns)

    def evaluate_policy(model, env, callback, **kwargs):
        info = {"position_error": 0.001, "orientation_error": 0.0, "torque": [0.0, 0.0, 0.0]}
        callback({"info": info, "i": 0, "done": True}, {})
        return [next(scripted)], [1]

    monkeypatch.setattr(sb3_callbacks, "evaluate_policy", evaluate_policy)
    paths = trainer.paths
    evaluation = TrackingEvalCallback(trainer.eval_env, paths, eval_freq=1, n_envs=1, n_eval_episodes=1, verbose=1)
    evaluation.init_callback(trainer.model)
    seen = []
    for i in range(len(returns)):
        paths.best_model.parent.mkdir(parents=True, exist_ok=True)
        paths.best_model.write_bytes(UNTOUCHED)
        capsys.readouterr()
        trainer.model.num_timesteps = 20 * (i + 1)
        evaluation.on_step()
        new_best = "(new best)" in capsys.readouterr().out
        seen.append((new_best, paths.best_model.read_bytes() != UNTOUCHED))
    return seen


def test_only_a_return_above_the_best_so_far_is_a_new_best_and_rewrites_the_best_model(
    trainer, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    # The first evaluation is the best so far; then one above it, one equal to the best, one
    # below it and one above it again.
    seen = evaluate(trainer, [-5.0, -3.0, -3.0, -4.0, -2.0], monkeypatch, capsys)
    assert seen == [(True, True), (True, True), (False, False), (False, False), (True, True)]


def test_a_resumed_run_starts_from_the_best_return_of_the_rows_before_it(
    trainer, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    paths: RunPaths = trainer.paths
    for steps, mean_return in ((20, -2.0), (40, -4.0)):  # the rows of the run it continues, its best -2
        append_eval_row(paths.eval_csv, EvalRow(steps, mean_return, 1.0, 1.0, 1.0))
    paths.best_model.parent.mkdir(parents=True, exist_ok=True)
    paths.best_model.write_bytes(UNTOUCHED)
    # -3 is below the earlier best: no new best, the earlier best model stays; -1 is above it.
    assert evaluate(trainer, [-3.0, -1.0], monkeypatch, capsys) == [(False, False), (True, True)]


def test_the_wall_time_limit_counts_minutes_it_goes_on_at_59_s_and_stops_at_60_s(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    now = [1000.0]
    monkeypatch.setattr(callbacks.time, "perf_counter", lambda: now[0])
    limit = WallTimeLimit(1.0)
    limit._on_training_start()  # learn begins at 1000 s on the clock
    now[0] = 1059.0
    assert limit._on_step() and not limit.stopped
    now[0] = 1060.0
    assert not limit._on_step() and limit.stopped
