"""puma-train where something around the training fails: no matplotlib, a training that diverges."""

from __future__ import annotations

from pathlib import Path

from train_helpers import SMOKE, TINY, set_args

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

    import pytest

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
