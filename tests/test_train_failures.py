"""puma-train where something around the training fails: no matplotlib, a training that diverges, an env
its config cannot build or an output folder it refuses (--check as the run), a config.yaml it cannot write."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from train_helpers import SMOKE, TINY, held_lock, set_args, smoke_config

from train.training.artifacts import RunPaths, read_eval_rows
from train.training.cli import main


def test_without_matplotlib_a_run_trains_and_says_it_draws_no_curve(tmp_path: Path, capsys, monkeypatch) -> None:
    import importlib.util

    from train.training import artifacts

    real = importlib.util.find_spec
    monkeypatch.setattr(
        artifacts.importlib.util, "find_spec", lambda name, *a: None if name == "matplotlib" else real(name, *a)
    )
    out = tmp_path / "no_plot"
    assert main([str(SMOKE), "--out", str(out), *set_args(*TINY)]) == 0
    paths = RunPaths(out)
    assert paths.model.is_file() and len(read_eval_rows(paths.eval_csv)) == 2
    assert not paths.learning_curve.exists()
    assert (
        "matplotlib is not installed (pip install 'puma-env[plot]'): no learning_curve.png" in capsys.readouterr().out
    )


def test_a_training_that_diverges_is_one_line_and_writes_no_nan_model(tmp_path: Path, capsys) -> None:
    out = tmp_path / "diverged"
    overrides = set_args(*TINY, "sac.learning_rate=1e6", "sac.ent_coef=1e6", "checkpoint_freq=100000")
    assert main([str(SMOKE), "--out", str(out), *overrides, "-q"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith("puma-train: error: the training diverged at step ") and "not finite" in err
    assert not RunPaths(out).model.exists()


def test_without_the_rl_extra_a_training_is_refused_in_one_line(tmp_path: Path, capsys, monkeypatch) -> None:
    # Before: a traceback ending in ModuleNotFoundError: No module named 'torch'.
    import importlib.util

    from train.training import cli

    real = importlib.util.find_spec
    monkeypatch.setattr(cli.importlib.util, "find_spec", lambda name, *a: None if name == "torch" else real(name, *a))
    assert main([str(SMOKE), "--check"]) == 0  # the config is checked without torch
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_code:
        main([str(SMOKE), "--out", str(tmp_path / "run")])
    assert exit_code.value.code == 2 and not (tmp_path / "run").exists()
    assert capsys.readouterr().err == (
        "puma-train: error: training needs torch, not installed: pip install torch==2.13.0 && "
        "pip install 'puma-env[rl]' (the rl extra)\n"
    )


INFEASIBLE = "env: infeasible trajectory: torque of joint 1 exceeds its limit of 156.4 Nm"


def test_check_refuses_a_config_whose_env_the_run_refuses(tmp_path: Path, capsys) -> None:
    # Before: --check printed the config and exited 0; the run then refused it, leaving its folder with a .lock.
    for extra in ([], ["--check"]):
        with pytest.raises(SystemExit) as exit_code:
            main([str(SMOKE), "--set", "env.payload=1e9", "--out", str(tmp_path / "run"), *extra])
        captured = capsys.readouterr()
        assert exit_code.value.code == 2 and captured.out == ""
        assert captured.err.startswith(f"puma-train: error: {INFEASIBLE}") and captured.err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def _files(folder: Path) -> dict[str, tuple[int, bytes]]:
    return {str(p): (p.stat().st_mtime_ns, p.read_bytes()) for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("seeds", [[], ["--seeds", "0", "1"]], ids=["run", "seeds"])
def test_check_refuses_the_output_folder_the_run_refuses(seeds: list[str], tmp_path: Path, capsys) -> None:
    # Before: --check exited 0 on a folder that held a run, was in use or was a file; the run then refused it.
    done = RunPaths(tmp_path / "done" / "seed_0" if seeds else tmp_path / "done")
    done.checkpoints.mkdir(parents=True)
    done.checkpoint(300).write_bytes(b"")  # only the names count here
    done.model.write_bytes(b"")
    (tmp_path / "file").write_text("not a folder\n", encoding="utf-8")
    refused = {  # how the line ends
        "done": f"out_dir {str(done.root)!r} already holds a run (model.zip, checkpoints/sac_300_steps.zip); pass "
        "--resume to continue it or --out DIR for a new one",
        "busy": "is in use by another puma-train run (pid 4242); wait for it to end or pass --out DIR for a new run",
        "file": "(Not a directory)" if seeds else "is a file, not a folder; pass --out DIR for a folder",
        "file/run": ": cannot create the folder (Not a directory)",
    }
    with held_lock(tmp_path / "busy" / "seed_1" if seeds else tmp_path / "busy", 4242):
        before = _files(tmp_path)
        for out, message in refused.items():
            for check in ([], ["--check"]):  # the same line
                with pytest.raises(SystemExit) as exit_code:
                    main([str(SMOKE), "--out", str(tmp_path / out), *seeds, *check])
                captured = capsys.readouterr()
                assert exit_code.value.code == 2 and captured.out == "" and captured.err.count("\n") == 1
                assert captured.err.startswith("puma-train: error: ") and captured.err.endswith(f"{message}\n")
        assert _files(tmp_path) == before  # nothing written
    assert sorted(p.name for p in tmp_path.iterdir()) == ["busy", "done", "file"]


def test_a_resume_to_fewer_steps_than_the_run_trained_is_refused_and_changes_nothing(tmp_path: Path, capsys) -> None:
    # Before: it printed "done at 40 steps (0 in this run)" and rewrote config.yaml (total_steps 20, below the
    # model's 40), model.zip and learning_curve.png.
    out = tmp_path / "run"
    assert main([str(SMOKE), "--out", str(out), *set_args(*TINY), "-q"]) == 0
    capsys.readouterr()
    before = _files(out)
    for check in ([], ["--check"]):
        with pytest.raises(SystemExit) as exit_code:
            main([str(SMOKE), "--out", str(out), "--resume", "--set", "total_steps=20", *check])
        captured = capsys.readouterr()
        assert exit_code.value.code == 2 and captured.out == ""
        assert captured.err == (
            f"puma-train: error: --resume: total_steps 20 is below the 40 steps the run in {str(out)!r} has trained "
            "(checkpoints/sac_40_steps.zip); set it to at least 40\n"
        )
    assert _files(out) == before


def test_a_first_run_that_fails_to_start_removes_only_the_folders_it_made(tmp_path: Path) -> None:
    from train.training.sac import Trainer

    with pytest.raises(ValueError, match=f"^{INFEASIBLE}"):
        Trainer(smoke_config(tmp_path / "new" / "run", "env.payload=1e9"))
    assert list(tmp_path.iterdir()) == []  # the run's folder, its .lock and the parent made for it are gone
    kept = tmp_path / "kept"
    (kept / "notes").mkdir(parents=True)
    with pytest.raises(ValueError, match=f"^{INFEASIBLE}"):
        Trainer(smoke_config(kept, "env.payload=1e9"))
    assert sorted(p.name for p in kept.iterdir()) == [".lock", "notes"]  # a folder that was there stays


def test_a_config_yaml_it_cannot_write_is_one_line(tmp_path: Path, capsys) -> None:
    # Before: a traceback (IsADirectoryError) from the config's write.
    (tmp_path / "config.yaml").mkdir()
    with pytest.raises(SystemExit) as exit_code:
        main([str(SMOKE), "--out", str(tmp_path), "-q"])
    assert exit_code.value.code == 2
    assert (
        capsys.readouterr().err
        == f"puma-train: error: cannot write {str(tmp_path / 'config.yaml')!r} (Is a directory)\n"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == [".lock", "config.yaml"]


GIB = 2**30
PPO_SMOKE = Path(__file__).resolve().parents[1] / "configs" / "ppo_smoke.yaml"


@pytest.mark.parametrize("check", [["--check"], []], ids=["check", "run"])
@pytest.mark.parametrize(
    ("config", "overrides", "message"),
    [
        (
            SMOKE,
            ["sac.buffer_size=10000000000"],
            "sac.buffer_size = 10000000000: the replay buffer would take 4.73 TiB (520 bytes a row: observation, "
            "next one, action, reward, done, timeout), more than this machine's memory (16 GiB: 33,038,209 rows "
            "at most)",
        ),
        (
            PPO_SMOKE,
            ["ppo.n_steps=100000000", "n_envs=4", "total_steps=400000000"],
            "ppo.n_steps * n_envs = 100000000 * 4 = 400000000: the rollout buffer would take 106 GiB (284 bytes a "
            "row: observation, action, reward, return, episode start, value, log-prob, advantage), more than this "
            "machine's memory (16 GiB: 60,492,497 rows at most)",
        ),
    ],
    ids=["sac", "ppo"],
)
def test_a_buffer_larger_than_the_memory_is_one_line_naming_its_setting(
    config: Path, overrides: list[str], message: str, check: list[str], tmp_path: Path, capsys, monkeypatch
) -> None:
    # Before: --check took it, and the run was a traceback (NumPy: Unable to allocate 2.26 TiB).
    from train.training import buffer_memory

    monkeypatch.setattr(buffer_memory, "physical_memory", lambda: 16 * GIB)  # the message's numbers, on any machine
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exit_code:
        main([str(config), "--out", str(out), *set_args(*overrides), *check])
    assert exit_code.value.code == 2
    assert capsys.readouterr().err == f"puma-train: error: {message}\n"
    assert not out.exists()


@pytest.mark.parametrize("algorithm", ["sac", "ppo"])
def test_the_buffer_bytes_checked_are_those_sb3_allocates(algorithm: str, tmp_path: Path) -> None:
    from stable_baselines3.common.buffers import ReplayBuffer, RolloutBuffer

    from train.training.buffer_memory import buffer_need
    from train.training.env_args import check_env

    config = smoke_config(tmp_path, f"algorithm={algorithm}", "n_envs=3", "sac.buffer_size=1000", "ppo.n_steps=50")
    observation, action = check_env(config)  # one env's spaces: 31 float64 entries, 3 float32 torques
    _, rows, per_row, _ = buffer_need(config, observation, action)
    if algorithm == "sac":
        buffer = ReplayBuffer(1000, observation, action, n_envs=3)
    else:
        buffer = RolloutBuffer(50, observation, action, n_envs=3)
    arrays = [value for value in vars(buffer).values() if isinstance(value, np.ndarray)]
    assert rows * per_row == sum(array.nbytes for array in arrays)  # every array SB3's buffer holds
    assert rows == (999 if algorithm == "sac" else 150)  # SAC: 333 rows of the 3 envs' transitions


def test_a_buffer_beyond_this_machines_memory_is_refused_at_check(tmp_path: Path, capsys) -> None:
    with pytest.raises(SystemExit) as exit_code:  # 4.73 TiB: more than any machine this runs on
        main([str(SMOKE), "--out", str(tmp_path / "run"), "--set", "sac.buffer_size=10000000000", "--check"])
    assert exit_code.value.code == 2
    assert "error: sac.buffer_size = 10000000000: the replay buffer would take 4.73 TiB" in capsys.readouterr().err


def test_a_buffer_the_system_will_not_allocate_is_one_line_and_writes_nothing(tmp_path: Path, capsys, monkeypatch):
    from train.training import buffer_memory

    monkeypatch.setattr(buffer_memory, "physical_memory", lambda: 2**62)  # the check lets it through to SB3
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exit_code:  # 10**15 transitions: beyond any address space, overcommitted or not
        main([str(SMOKE), "--out", str(out), "--set", "sac.buffer_size=1000000000000000", "-q"])
    assert exit_code.value.code == 2
    err = capsys.readouterr().err
    assert (
        err.startswith(
            "puma-train: error: sac.buffer_size = 1000000000000000: the model's buffer cannot be allocated (Unable to "
            "allocate "
        )
        and err.count("\n") == 1
    ), err
    assert not out.exists()


@pytest.mark.parametrize("vec_env", ["native", "dummy"])
def test_more_envs_than_the_memory_holds_are_refused_at_check(vec_env: str, tmp_path: Path, capsys, monkeypatch):
    # Before: --check built one env and passed it; the run then built envs until the system killed it.
    from puma_env import memory
    from puma_env.vector import ENV_BYTES

    monkeypatch.setattr(memory, "available_memory", lambda: 3 * ENV_BYTES)  # three envs at most
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exit_code:
        main([str(SMOKE), "--out", str(out), *set_args("n_envs=4", f"vec_env={vec_env}"), "--check"])
    assert exit_code.value.code == 2
    assert capsys.readouterr().err.startswith("puma-train: error: n_envs must be at most 3 with ")
    assert not out.exists()
