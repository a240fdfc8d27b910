"""puma-train's Ctrl-C and its output folder: the printed resume command continues the run that
stopped (its overrides included), the model is saved at the top, and one folder takes one run.

Every run here uses configs/sac_smoke.yaml (1 s episodes, [16, 16] networks) cut to
train_helpers.TINY (a few dozen env steps).
"""

from __future__ import annotations

import os
import shlex
import signal
import sys
import types
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml
from stable_baselines3 import SAC
from train_helpers import SMOKE, TINY, held_lock, interrupt_at, set_args, smoke_config, tiny_config

from train.training.artifacts import EVAL_COLUMNS, RunPaths, latest_checkpoint, read_eval_rows
from train.training.cli import main
from train.training.config import load_config

HINT = "puma-train: continue with: puma-train "


def test_the_printed_command_continues_the_interrupted_run_with_its_overrides(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "long"
    interrupt_at(monkeypatch, 30)
    overrides = set_args(*TINY, "total_steps=50", "eval_freq=25")  # the file says 300 and 150
    assert main([str(SMOKE), *overrides, "--out", str(out), "-q"]) == 130
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("puma-train: interrupted at 30 steps")
    assert printed[-1].startswith(HINT)
    paths = RunPaths(out)

    assert main(shlex.split(printed[-1].removeprefix(HINT))) == 0
    assert "puma-train: done at 50 steps (20 in this run" in capsys.readouterr().out
    assert SAC.load(paths.model, device="cpu").num_timesteps == 50
    assert [row.timesteps for row in read_eval_rows(paths.eval_csv)] == [25, 50]
    assert load_config(paths.config) == tiny_config(out, "total_steps=50", "eval_freq=25")

    # A --set on the resume goes on top of the run's own config; the settings of the model may not change.
    assert main([str(SMOKE), "--out", str(out), "--resume", "--set", "total_steps=60", "-q"]) == 0
    assert load_config(paths.config) == tiny_config(out, "total_steps=60", "eval_freq=25")
    capsys.readouterr()
    assert main([str(SMOKE), "--out", str(out), "--resume", "-q"]) == 0  # finished: nothing to train
    assert capsys.readouterr().out.splitlines()[-1] == (
        "puma-train: the run had reached its total_steps already; to train on, raise it: "
        f"puma-train {SMOKE} --out {out} --resume --set total_steps=120"
    )
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(out), "--resume", "--set", "seed=5"])
    assert exit_.value.code == 2
    assert "--resume: the config differs from the run in" in capsys.readouterr().err


def test_check_with_resume_prints_the_config_it_would_continue(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from train.training.config import dump_config

    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exit_:  # nothing to continue: the check says so, as the run would
        main([str(SMOKE), "--out", str(out), "--resume", "--check"])
    assert exit_.value.code == 2
    paths = RunPaths(out)
    assert (
        _error_line(capsys)
        == f"puma-train: error: --resume: no checkpoint sac_<N>_steps.zip in {str(paths.checkpoints)!r}"
    )
    paths.checkpoints.mkdir(parents=True)
    paths.checkpoint(20).write_bytes(b"")  # only its name counts for the check
    paths.config.write_text(dump_config(smoke_config(out, "total_steps=1234")), encoding="utf-8")
    # An eval_freq above the file's total_steps (300) but not the run's: it evaluates.
    assert main([str(SMOKE), "--out", str(out), "--resume", "--check", "--set", "eval_freq=1000"]) == 0
    printed = capsys.readouterr().out
    assert "total_steps: 1234" in printed and "eval_freq: 1000" in printed
    # Above the resumed total too: the run has evaluated before, so it is not refused as one that never does.
    assert main([str(SMOKE), "--out", str(out), "--resume", "--check", "--set", "eval_freq=2000"]) == 0


@pytest.mark.parametrize("seeds", [[], ["--seeds", "0"]], ids=["run", "seeds"])
def test_a_resume_of_the_folder_a_set_out_dir_names_continues_that_folders_config(
    seeds: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from train.training.config import dump_config

    out = tmp_path / "run"
    run = out / "seed_0" if seeds else out
    paths = RunPaths(run)
    paths.checkpoints.mkdir(parents=True)
    paths.checkpoint(20).write_bytes(b"")  # only its name counts for the check
    paths.config.write_text(dump_config(smoke_config(run, "sac.learning_rate=0.000123", "seed=0")), encoding="utf-8")
    # No --out: the folder is the out_dir of the --set, and its config.yaml is the one continued.
    assert main([str(SMOKE), "--set", f"out_dir={out}", "--resume", "--check", *seeds]) == 0
    printed = yaml.safe_load(capsys.readouterr().out)
    assert (printed["out_dir"], printed["sac"]["learning_rate"]) == (str(run), 0.000123)


# --- one run per folder ------------------------------------------------------------------------------


def _error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err.strip()


def test_a_second_run_on_a_folder_in_use_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "busy"
    with held_lock(out, 4242), pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(out), "-q"])
    assert exit_.value.code == 2
    assert _error_line(capsys) == (
        f"puma-train: error: out_dir {str(out)!r} is in use by another puma-train run (pid 4242); "
        "wait for it to end or pass --out DIR for a new run"
    )
    assert sorted(p.name for p in out.iterdir()) == [".lock"]  # nothing was written


def test_a_live_run_holds_its_folder_until_it_is_closed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from train.training.sac import Trainer

    out = tmp_path / "run"
    trainer = Trainer(smoke_config(out), verbose=0)
    try:
        with pytest.raises(SystemExit) as exit_:
            main([str(SMOKE), "--out", str(out), "-q"])
        assert exit_.value.code == 2
        assert f"is in use by another puma-train run (pid {os.getpid()})" in _error_line(capsys)
    finally:
        trainer.close()
    # Released (the lock file stays, and is harmless): the folder takes a new run.
    Trainer(smoke_config(tmp_path / "run"), verbose=0).close()
    assert RunPaths(out).lock.is_file()


def test_a_lock_taken_over_a_longer_stale_pid_names_only_this_process(tmp_path: Path) -> None:
    from train.training.out_dir import RunLock

    paths = RunPaths(tmp_path / "run")
    paths.root.mkdir()
    paths.lock.write_text("1234567890123\n", encoding="ascii")  # left by a run that ended
    lock = RunLock(paths)
    try:
        assert paths.lock.read_text(encoding="ascii") == f"{os.getpid()}\n"
    finally:
        lock.release()


def test_seeds_refuse_a_seed_folder_in_use_before_any_seed_starts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "multi"
    with held_lock(out / "seed_1", 4343):
        with pytest.raises(SystemExit) as exit_:
            main([str(SMOKE), "--out", str(out), "--seeds", "0", "1"])
        assert exit_.value.code == 2
        line = _error_line(capsys)
    assert f"out_dir {str(out / 'seed_1')!r} is in use by another puma-train run (pid 4343)" in line
    assert not (out / "seed_0").exists()  # no seed was started


@pytest.mark.parametrize(
    ("target", "message"),
    [("file", "out_dir {out!r} is a file, not a folder; pass --out DIR for a folder"),
     ("file/run", "out_dir {out!r}: cannot create the folder (Not a directory)")],
)  # fmt: skip
def test_an_out_dir_that_cannot_be_a_folder_gets_one_line(
    tmp_path: Path, target: str, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file").write_text("not a folder\n", encoding="utf-8")
    out = tmp_path / target
    with pytest.raises(SystemExit) as exit_:
        main([str(SMOKE), "--out", str(out), "-q"])
    assert exit_.value.code == 2
    assert _error_line(capsys) == "puma-train: error: " + message.format(out=str(out))
    with pytest.raises(SystemExit) as exit_:  # each seed's folder, before any seed starts
        main([str(SMOKE), "--out", str(out), "-q", "--seeds", "0", "1"])
    assert exit_.value.code == 2
    assert _error_line(capsys).endswith(f"{str(out / 'seed_0')!r}: cannot create the folder (Not a directory)")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_a_second_interrupt_while_the_run_saves_waits_for_the_model(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import signal

    from train.training import sac

    original = sac.save_model

    def impatient_save(model, path):  # the user presses Ctrl-C again as the interrupted run saves
        os.kill(os.getpid(), signal.SIGINT)
        return original(model, path)

    interrupt_at(monkeypatch, 20)
    monkeypatch.setattr(sac, "save_model", impatient_save)
    assert main([str(SMOKE), *set_args(*TINY), "--out", str(tmp_path / "run"), "-q"]) == 130
    assert "saving the checkpoint and model.zip" in capsys.readouterr().err
    assert SAC.load(RunPaths(tmp_path / "run").model, device="cpu").num_timesteps == 20


class _CtrlC(types.ModuleType):
    """A module a Ctrl-C stops as it loads: a name imported from it raises KeyboardInterrupt."""

    def __getattr__(self, name: str) -> object:
        if name.startswith("__"):  # what the import system and inspect look up
            raise AttributeError(name)
        raise KeyboardInterrupt


def _exit_status(call: Callable[[], object]) -> object:
    """What ``call`` returns or exits with; a Ctrl-C it lets through (a traceback) fails the test, not the session."""
    try:
        return call()
    except SystemExit as exit_:
        return exit_.code
    except KeyboardInterrupt:
        pytest.fail("the Ctrl-C went through: a traceback")


def _interrupted(*args: object) -> None:
    raise KeyboardInterrupt


@pytest.mark.parametrize(
    ("stage", "seeds"),
    [("the model is built", []), ("torch loads", []), ("the env is checked", []),
     ("the env is checked", ["--seeds", "0"])],
    ids=["model", "torch", "env", "seeds-env"],
)  # fmt: skip
def test_ctrl_c_before_the_training_gets_one_line(
    stage: str, seeds: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # Before: a Ctrl-C as torch loaded (the first seconds) or while the env was checked printed a traceback.
    from train.training import cli, sac

    if stage == "the model is built":
        monkeypatch.setattr(sac.Trainer, "_make_model", _interrupted)
    elif stage == "torch loads":
        monkeypatch.setitem(sys.modules, "train.training.sac", _CtrlC("train.training.sac"))
    else:
        monkeypatch.setattr(cli, "check_env", _interrupted)
    out = tmp_path / "run"
    assert _exit_status(lambda: main([str(SMOKE), "--out", str(out), "-q", *seeds])) == 130
    assert _error_line(capsys) == f"puma-train: interrupted before the training began; nothing was trained in {out}"
    assert not out.exists()  # nothing written, the folder a first run made released and removed


# A Ctrl-C while the command line itself loads: tests/test_cli_interrupt.py.


def test_a_resume_drops_the_row_a_killed_run_left_half_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main([str(SMOKE), *set_args(*TINY, "total_steps=20"), "--out", str(out), "-q"]) == 0
    paths = RunPaths(out)
    whole = paths.eval_csv.read_text(encoding="utf-8")
    paths.eval_csv.write_text(whole + "40,31.2", encoding="utf-8")  # killed as it appended a row
    with pytest.raises(ValueError, match=r"eval\.csv: line 3 is not a whole evaluation row of 8 numbers: '40,31.2'$"):
        read_eval_rows(paths.eval_csv)
    assert main([str(SMOKE), "--out", str(out), "--resume", "--set", "total_steps=40", "-q"]) == 0
    assert [row.timesteps for row in read_eval_rows(paths.eval_csv)] == [20, 40]

    lines = paths.eval_csv.read_text(encoding="utf-8").splitlines()
    paths.eval_csv.write_text("\n".join([lines[0], "20,abc", *lines[2:]]) + "\n", encoding="utf-8")
    with pytest.raises(SystemExit) as exit_:  # a bad row elsewhere is not a torn last one: named, not dropped
        main([str(SMOKE), "--out", str(out), "--resume", "--set", "total_steps=60", "-q"])
    assert exit_.value.code == 2
    assert _error_line(capsys).endswith("eval.csv: line 2 is not a whole evaluation row of 8 numbers: '20,abc'")


def test_a_resume_reads_an_eval_csv_with_a_torn_last_row_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import csv

    from train.training.sac import Trainer

    out = tmp_path / "run"
    assert main([str(SMOKE), *set_args(*TINY, "total_steps=20"), "--out", str(out), "-q"]) == 0
    paths = RunPaths(out)
    whole = paths.eval_csv.read_text(encoding="utf-8")
    paths.eval_csv.write_text(whole + "40,31.2", encoding="utf-8")  # killed as it appended a row
    reader, read = csv.reader, []
    monkeypatch.setattr(csv, "reader", lambda stream, *a, **k: read.append(stream.name) or reader(stream, *a, **k))
    Trainer(tiny_config(out, "total_steps=40"), resume=True, verbose=0).close()
    monkeypatch.undo()
    assert read == [str(paths.eval_csv)]  # one reading, the torn row dropped from it
    assert paths.eval_csv.read_text(encoding="utf-8") == whole


def test_a_bad_evaluation_row_is_named_by_its_line_in_the_file(tmp_path: Path) -> None:
    from train.training.artifacts import EVAL_COLUMNS

    path = tmp_path / "eval.csv"
    path.write_text(",".join(EVAL_COLUMNS) + "\n\n20,abc\n", encoding="utf-8")  # a blank line 2, the bad row on 3
    with pytest.raises(ValueError, match=r"eval\.csv: line 3 is not a whole evaluation row of 8 numbers: '20,abc'$"):
        read_eval_rows(path)


def test_a_run_killed_before_its_first_checkpoint_says_how_to_start_it_again(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "killed"
    paths = RunPaths(out)
    paths.root.mkdir()
    paths.eval_csv.write_text(",".join(EVAL_COLUMNS) + "\n", encoding="utf-8")  # what a kill after an evaluation leaves
    how = (
        f"it ended before its first checkpoint, so there is nothing to continue: remove {str(out)!r} to start "
        "it again there, or pass --out DIR for a new run"
    )
    from train.training.sac import Trainer

    with pytest.raises(ValueError) as error:
        Trainer(tiny_config(out))
    assert str(error.value) == f"out_dir {str(out)!r} already holds a run (eval.csv): {how}"
    with pytest.raises(SystemExit):
        main([str(SMOKE), "--out", str(out), "--resume", "--check"])
    line = _error_line(capsys)
    assert line == f"puma-train: error: --resume: no checkpoint sac_<N>_steps.zip in {str(paths.checkpoints)!r}: {how}"


def test_a_checkpoint_interrupted_while_it_writes_keeps_the_last_whole_one(tmp_path: Path) -> None:
    from train.training.artifacts import save_checkpoint

    class Model:  # the part of an SB3 model a checkpoint writes
        num_timesteps, replay_buffer = 20, object()

        def get_vec_normalize_env(self) -> None:
            return None

        def save(self, path: Path) -> None:
            Path(path).write_bytes(b"model")

        def save_replay_buffer(self, path: Path) -> None:
            if self.num_timesteps == 40:
                raise KeyboardInterrupt  # Ctrl-C as the second checkpoint writes its buffer
            Path(path).write_bytes(b"buffer")

    paths = RunPaths(tmp_path / "run")
    paths.checkpoints.mkdir(parents=True)
    model = Model()
    save_checkpoint(model, paths, replay_buffer=True)
    model.num_timesteps = 40
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(model, paths, replay_buffer=True)
    checkpoint = latest_checkpoint(paths)  # the first checkpoint, whole: its model and its buffer
    assert checkpoint is not None and checkpoint.steps == 20 and checkpoint.replay_buffer is not None


def test_an_evaluation_that_ctrl_c_cut_short_is_played_when_the_run_resumes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from train.training.callbacks import TrackingEvalCallback

    original = TrackingEvalCallback._log_success_callback
    sent: list[int] = []

    def during_evaluation(self: TrackingEvalCallback, locals_: dict, globals_: dict) -> None:
        if self.num_timesteps == 20 and not sent:  # the checkpoint at 20 is saved, its evaluation plays
            sent.append(1)
            os.kill(os.getpid(), signal.SIGTERM)  # which a run takes as Ctrl-C
        original(self, locals_, globals_)

    monkeypatch.setattr(TrackingEvalCallback, "_log_success_callback", during_evaluation)
    out = tmp_path / "cut"
    assert main([str(SMOKE), "--out", str(out), *set_args(*TINY), "-q"]) == 130
    paths = RunPaths(out)
    assert read_eval_rows(paths.eval_csv) == [] and latest_checkpoint(paths).steps == 20
    assert main([str(SMOKE), "--out", str(out), "--resume", "-q"]) == 0
    assert [r.timesteps for r in read_eval_rows(paths.eval_csv)] == [20, 40]  # as an uninterrupted run's
