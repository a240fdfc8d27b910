"""puma-train --seeds around its runs: the bounds of a seed, a resume after an interrupt that came
before every seed had started, and SIGTERM to the command passed on to the seeds, with the command
that continues them printed.

The seeds' processes are stood in for by ``FakeProcess`` (no training here: what is checked is the
command each seed gets and what the parent does with its processes)."""

from __future__ import annotations

import os
import shlex
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import IO, ClassVar

import numpy as np
import pytest
from messages import exactly
from train_helpers import SMOKE, set_args, smoke_config

from train.training import seeds as seeds_module
from train.training.artifacts import RunPaths, read_eval_rows
from train.training.cli import build_parser, main
from train.training.seeding import check_seed
from train.training.seeds import SeedRun, check_seed_folders, run_seeds, seed_runs


class FakeProcess:
    """A seed's process: it ends at its first poll with ``code``, or, with ``code`` None, runs until
    terminated (then ends as an interrupted run does, with 130)."""

    started: ClassVar[list[list[str]]] = []  # the commands of the seeds started
    exit_code: ClassVar[int | None] = 0
    exit_codes: ClassVar[list[int]] = []  # those of the next seeds started, in turn (then exit_code)

    def __init__(self, cmd: list[str], stdout: IO[bytes], **_kwargs: object) -> None:
        FakeProcess.started.append(cmd)
        self.code: int | None = FakeProcess.exit_codes.pop(0) if FakeProcess.exit_codes else self.exit_code
        if self.code not in (None, 0):  # as a run with a bad config ends its log
            stdout.write(b"puma-train: error: sac.gamma must be a finite number in [0, 1), got 1.0\n")

    def poll(self) -> int | None:
        return self.code

    def terminate(self) -> None:
        self.code = 130

    def wait(self) -> int:
        assert self.code is not None, "waited on a seed that was never stopped"
        return self.code


@pytest.fixture
def fake_processes(monkeypatch: pytest.MonkeyPatch) -> Iterator[type[FakeProcess]]:
    FakeProcess.started = []
    FakeProcess.exit_code = 0
    FakeProcess.exit_codes = []
    monkeypatch.setattr(seeds_module.subprocess, "Popen", FakeProcess)
    monkeypatch.setattr(seeds_module, "POLL_S", 0.0)
    yield FakeProcess


def _checkpoint(run: SeedRun) -> None:
    paths = RunPaths(run.out_dir)
    paths.checkpoints.mkdir(parents=True)
    paths.checkpoint(20).write_bytes(b"")  # only its name counts here


def test_a_seed_numpy_cannot_take_is_refused_before_any_seed_starts(
    tmp_path: Path, fake_processes: type[FakeProcess], capsys
) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(tmp_path / "x"), "--seeds", "0", "4294967296"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err == (
        "puma-train: error: --seeds must each be a whole number <= 4294967295 (NumPy's largest seed), "
        "got [0, 4294967296]\n"
    )
    assert not (tmp_path / "x").exists() and fake_processes.started == []
    with pytest.raises(ValueError, match=exactly(  # the config's seed check says the same rule
        "seed must be a whole number <= 4294967295 (NumPy's largest seed), got 4294967296"
    )):  # fmt: skip
        check_seed("seed", 4294967296)


def test_a_resume_starts_afresh_the_seeds_an_interrupt_stopped_before_they_began(
    tmp_path: Path, fake_processes: type[FakeProcess], capsys
) -> None:
    runs = seed_runs(tmp_path / "multi", [0, 1, 2])
    _checkpoint(runs[0])
    _checkpoint(runs[1])  # seed 2 had not started (--jobs 2)
    fresh = check_seed_folders(runs, resume=True)
    assert fresh == [runs[2]]
    assert run_seeds(str(SMOKE), runs, ["total_steps=40"], True, 2, fresh) == 0
    resumed = ["--resume" in cmd for cmd in fake_processes.started]
    assert resumed == [True, True, False]
    assert all("--set=total_steps=40" in cmd for cmd in fake_processes.started)
    assert "seed 2 has no checkpoint" in capsys.readouterr().out


def test_a_resume_with_no_checkpoint_in_any_seed_folder_is_refused(
    tmp_path: Path, fake_processes: type[FakeProcess], capsys
) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(tmp_path / "typo"), "--seeds", "0", "1", "--resume"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("puma-train: error: --resume: no seed folder holds a checkpoint sac_<N>_steps.zip"), err
    assert not (tmp_path / "typo").exists() and fake_processes.started == []


def test_a_seed_folder_that_holds_a_run_is_refused_before_any_seed_starts(
    tmp_path: Path, fake_processes: type[FakeProcess], capsys
) -> None:
    # Before: every seed started; those whose folder held a run exited 2 in their train.log, the others trained.
    runs = seed_runs(tmp_path / "multi", [0, 1])
    _checkpoint(runs[1])
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(tmp_path / "multi"), "--seeds", "0", "1"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err == (
        f"puma-train: error: out_dir {str(runs[1].out_dir)!r} already holds a run (checkpoints/sac_20_steps.zip); "
        "pass --resume to continue it or --out DIR for a new one\n"
    )
    assert fake_processes.started == [] and not runs[0].out_dir.exists()
    # A resume starts afresh a seed without a checkpoint: one whose folder holds a run is refused as well.
    runs[0].out_dir.mkdir()
    (runs[0].out_dir / "model.zip").write_bytes(b"")  # as a run killed before its first checkpoint leaves
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(tmp_path / "multi"), "--seeds", "0", "1", "--resume"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"puma-train: error: out_dir {str(runs[0].out_dir)!r} already holds a run (model.zip): "), err
    assert err.count("\n") == 1 and fake_processes.started == []


def test_a_resume_of_seeds_to_fewer_steps_than_a_seed_trained_is_refused_before_any_seed_starts(
    tmp_path: Path, fake_processes: type[FakeProcess], capsys
) -> None:
    runs = seed_runs(tmp_path / "multi", [0, 1])
    _checkpoint(runs[1])  # seed 0 starts afresh
    seeds = ["--seeds", "0", "1", "--resume", *set_args("total_steps=10", "eval_freq=10")]
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(tmp_path / "multi"), *seeds])
    assert exit_.value.code == 2
    assert capsys.readouterr().err == (
        f"puma-train: error: --resume: total_steps 10 is below the 20 steps the run in {str(runs[1].out_dir)!r} has "
        "trained (checkpoints/sac_20_steps.zip); set it to at least 20\n"
    )
    assert fake_processes.started == [] and not runs[0].out_dir.exists()


def test_sigterm_reaches_the_seeds_and_the_command_that_continues_them_is_printed(
    tmp_path: Path, fake_processes: type[FakeProcess], monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    fake_processes.exit_code = None  # the seeds train until stopped
    polls: list[int] = []
    original_poll = FakeProcess.poll

    def poll(self: FakeProcess) -> int | None:
        polls.append(1)
        if len(polls) == 1:
            os.kill(os.getpid(), signal.SIGTERM)  # e.g. a job scheduler ending the command
        return original_poll(self)

    monkeypatch.setattr(FakeProcess, "poll", poll)

    def not_handled(signum: int, frame: object) -> None:
        raise RuntimeError("SIGTERM reached the test's own handler")

    previous = signal.signal(signal.SIGTERM, not_handled)  # the default would end pytest itself
    try:
        runs = seed_runs(tmp_path / "multi", [0, 1, 2])
        check_seed_folders(runs)
        assert run_seeds(str(SMOKE), runs, ["total_steps=40"], False, 2) == 130
        assert signal.getsignal(signal.SIGTERM) is not_handled  # restored
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert len(fake_processes.started) == 2  # seed 2 never started
    out = capsys.readouterr().out.splitlines()
    assert "puma-train: seed 0 interrupted" in out[-3] and "puma-train: seed 1 interrupted" in out[-2]
    hint = out[-1].removeprefix("puma-train: continue with: ")
    assert hint != out[-1]
    args = build_parser().parse_args(shlex.split(hint)[1:])
    assert (args.config, args.seeds, args.out) == (str(SMOKE), [0, 1, 2], str(tmp_path / "multi"))
    assert (args.overrides, args.jobs, args.resume) == (["total_steps=40"], 2, True)


def test_a_second_ctrl_c_while_the_seeds_save_waits_for_them(
    tmp_path: Path, fake_processes: type[FakeProcess], monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    fake_processes.exit_code = None  # the seeds train until stopped
    sent: list[int] = []

    def poll(self: FakeProcess) -> int | None:
        if not sent:
            sent.append(1)
            os.kill(os.getpid(), signal.SIGINT)  # the first Ctrl-C: the seeds save their checkpoints
        return self.code

    def wait(self: FakeProcess) -> int:
        if len(sent) == 1:
            sent.append(2)
            os.kill(os.getpid(), signal.SIGINT)  # a second one while the first seed is still saving
        self.code = 130
        return 130

    monkeypatch.setattr(FakeProcess, "poll", poll)
    monkeypatch.setattr(FakeProcess, "wait", wait)
    runs = seed_runs(tmp_path / "multi", [0, 1])
    check_seed_folders(runs)
    assert run_seeds(str(SMOKE), runs, ["total_steps=40"], False, 2) == 130
    captured = capsys.readouterr()
    out = captured.out.splitlines()
    assert "puma-train: seed 0 interrupted" in out[-3] and "puma-train: seed 1 interrupted" in out[-2]
    assert out[-1].startswith("puma-train: continue with: ")
    assert "waiting for the seeds to save their checkpoints" in captured.err


def test_a_failing_seed_says_why(tmp_path: Path, fake_processes: type[FakeProcess], capsys) -> None:
    fake_processes.exit_code = 2
    runs = seed_runs(tmp_path / "multi", [0])
    check_seed_folders(runs)
    assert run_seeds(str(SMOKE), runs, [], False, 1) == 2
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == (
        f"puma-train: seed 0's {runs[0].log}: puma-train: error: sac.gamma must be a finite number in [0, 1), got 1.0"
    )


def test_of_two_failing_seeds_the_first_ones_status_is_the_commands(
    tmp_path: Path, fake_processes: type[FakeProcess]
) -> None:
    fake_processes.exit_codes = [2, 1]  # seed 0 exits first, with 2 (one at a time)
    runs = seed_runs(tmp_path / "multi", [0, 1])
    check_seed_folders(runs)
    assert run_seeds(str(SMOKE), runs, [], False, 1) == 2


def test_jobs_without_seeds_is_refused(tmp_path: Path, capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(tmp_path / "x"), "--jobs", "2", "--check"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err == "puma-train: error: --jobs 2 needs --seeds: it is how many seeds train at once\n"


def test_no_training_env_is_seeded_with_the_validation_or_the_test_paths_seed() -> None:
    # Before: a resume reseeded with seed + steps, so seed 1 resumed at step 900000 trained env 0
    # on the test set's seed (900001) and env 1 on the validation paths' (900002).
    from train.training.seeding import RESERVED_SEEDS, training_env_seed

    assert training_env_seed(0, 16) == 0 and training_env_seed(899_985, 16) == 899_985  # 899985..900000
    assert training_env_seed(1 + 900_000, 16) == 900_003 and training_env_seed(900_000, 1) == 900_000
    assert training_env_seed(900_001, 1) == 900_003 and training_env_seed(2**32 + 5, 4) == 5
    for seed in range(899_900, 900_010):
        base = training_env_seed(seed, 32)
        assert not any(base <= r < base + 32 for r in RESERVED_SEEDS)


def test_a_resume_that_would_reach_a_reserved_seed_trains_past_it(tmp_path: Path, monkeypatch) -> None:
    from stable_baselines3.common.base_class import BaseAlgorithm

    from train.training.sac import Trainer

    seeded: list[int] = []
    real = BaseAlgorithm.set_random_seed
    monkeypatch.setattr(
        BaseAlgorithm, "set_random_seed", lambda self, seed=None: seeded.append(seed) or real(self, seed)
    )
    run = ("checkpoint_freq=20", "eval_freq=100000", "seed=899981")
    first = Trainer(smoke_config(tmp_path / "run", "total_steps=20", *run), verbose=0)
    first.run()
    first.close()
    Trainer(smoke_config(tmp_path / "run", "total_steps=40", *run), resume=True, verbose=0).close()
    assert seeded[-1] == 900_003  # 899981 + 20 = 900001, the test set's seed: moved past it and 900002


def test_every_evaluation_of_a_fixed_path_plays_the_same_episodes(tmp_path: Path) -> None:
    # Before: on a fixed path the evaluation env was seeded once, so each evaluation played other
    # starts and the best model was picked across different episodes. With learning_starts past
    # the run the policy does not change, so its two evaluations must give one return.
    out = tmp_path / "run"
    overrides = set_args("total_steps=40", "eval_freq=20", "sac.learning_starts=1000")
    assert main([str(SMOKE), "--out", str(out), *overrides, "-q"]) == 0
    rows = read_eval_rows(RunPaths(out).eval_csv)
    assert [r.timesteps for r in rows] == [20, 40] and rows[0].mean_return == rows[1].mean_return


def test_the_evaluation_on_a_fixed_path_plays_the_start_of_one_env_seeded_seed_plus_10000(tmp_path: Path) -> None:
    from train.training.sac import EnvFactory, Trainer

    trainer = Trainer(smoke_config(tmp_path / "run", "seed=7"), verbose=0)
    one = EnvFactory(trainer.config.env)()
    try:
        trainer.eval_env.reset()
        one.reset(seed=7 + 10_000)
        evaluated = trainer.eval_env.venv.core.plants.state[0]  # VecMonitor over the validation batch
        np.testing.assert_array_equal(evaluated, one.unwrapped.core.plants.state[0])
    finally:
        one.close()
        trainer.close()
