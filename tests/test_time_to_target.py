"""The training studies that read run folders: time to a validation RMS per run and per algorithm,
and the PPO sweep's commands and table (run folders written here, nothing trained)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from train_helpers import ROOT, write_yaml

from train.studies import ppo_sweep, time_to_target
from train.training.artifacts import EvalRow, append_eval_row
from train.training.config import load_config


def _run(folder: Path, algorithm: str, rms: list[float], seconds_per_eval: float) -> Path:
    folder.mkdir(parents=True)
    write_yaml(folder / "config.yaml", {"algorithm": algorithm})
    for k, value in enumerate(rms, start=1):
        row = EvalRow(1000 * k, -1.0, 100.0, value, 2 * value, 0.5, 300.0, seconds_per_eval * k)
        append_eval_row(folder / "eval.csv", row)
    return folder


def test_time_to_target_per_run_and_per_algorithm(tmp_path: Path, capsys) -> None:
    runs = [
        _run(tmp_path / "sac_0", "sac", [3.0, 1.0, 0.4], 60.0),  # 0.5 mm at its third evaluation, 3 min
        _run(tmp_path / "sac_1", "sac", [3.0, 2.0, 0.9], 60.0),  # never
        _run(tmp_path / "ppo_0", "ppo", [0.6, 0.3], 30.0),  # at its second, 1 min
        _run(tmp_path / "ppo_1", "ppo", [0.45, 0.2], 30.0),  # at its first, 0.5 min
    ]
    out = tmp_path / "table.md"
    assert time_to_target.main([*map(str, runs), "--target-mm", "0.5", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert printed == out.read_text(encoding="utf-8")
    lines = printed.splitlines()
    assert lines[2].split(" | ")[1:4] == ["sac", "3000", "3.0"]
    assert lines[3].split(" | ")[1:4] == ["sac", "not reached", "–"]
    summary = lines[lines.index("") + 1 :]
    assert summary[2] == "| sac | 1 of 2 | 3.0 | 3000 | 0.650 | 3.0 |"
    assert summary[3] == "| ppo | 2 of 2 | 0.8 | 1500 | 0.250 | 1.0 |"


def test_the_orientation_target_holds_back_a_run(tmp_path: Path) -> None:
    run = _run(tmp_path / "r", "ppo", [0.4], 60.0)
    assert time_to_target.summarize(run, 0.5, 0.1)["steps_to_target"] is None
    assert time_to_target.summarize(run, 0.5, 1.0)["minutes_to_target"] == 1.0


def test_a_resumed_run_adds_the_clock_of_its_part_before(tmp_path: Path) -> None:
    # eval.csv's wall_s starts again at 0 when a run resumes: 60, 120, then 30, 90 s after the resume.
    run = tmp_path / "resumed"
    run.mkdir()
    write_yaml(run / "config.yaml", {"algorithm": "sac"})
    for steps, rms, wall in ((1000, 3.0, 60.0), (2000, 1.0, 120.0), (3000, 0.6, 30.0), (4000, 0.4, 90.0)):
        append_eval_row(run / "eval.csv", EvalRow(steps, -1.0, 100.0, rms, 2 * rms, 0.5, 300.0, wall))
    summary = time_to_target.summarize(run, 0.5, None)
    assert summary["minutes_to_target"] == pytest.approx((120.0 + 90.0) / 60.0)  # not 1.5
    assert summary["evaluated_minutes"] == pytest.approx(3.5)
    assert summary["steps_per_s"] == pytest.approx(4000 / 210.0)


def test_sweep_rows_are_one_change_each_at_the_configs_pace(tmp_path: Path) -> None:
    config = ROOT / "configs" / "ppo_torque.yaml"
    base = load_config(config)
    cmd = ppo_sweep.command(config, "n_envs=64", 3.5, tmp_path)
    assert cmd[:4] == [sys.executable, "-m", "train", str(config)]
    steps = int(base.total_steps * 3.5 / base.max_minutes)
    assert cmd[4:-3] == ["--set=n_envs=64", "--set=max_minutes=3.5", f"--set=total_steps={steps}", "--set=seed=0"]
    assert cmd[-3:] == ["--out", str(tmp_path / "n_envs_64"), "-q"]
    for row in ppo_sweep.ROWS:  # every row's overrides make a valid config
        load_config(config, ppo_sweep.ROWS[row])


def test_sweep_table_reads_each_rows_eval_csv(tmp_path: Path) -> None:
    _run(tmp_path / "shipped", "ppo", [0.5, 0.2, 0.25], 60.0)
    text = ppo_sweep.table(["shipped", "n_epochs=5"], tmp_path)
    lines = text.splitlines()
    assert lines[2] == "| shipped | 3000 | 3.0 | 17 | 0.250 | 0.200 | 2000 |"
    assert lines[3].startswith("| n_epochs=5 | no evaluation |")


def test_sweep_refuses_a_bad_budget(capsys) -> None:
    with pytest.raises(SystemExit):
        ppo_sweep.main(["--minutes", "0", "--table-only"])
    assert "--minutes must be > 0" in capsys.readouterr().err


def test_a_run_exactly_at_the_targets_reaches_them_and_the_last_orientation_is_the_last_rows(tmp_path: Path) -> None:
    run = tmp_path / "r"
    run.mkdir()
    write_yaml(run / "config.yaml", {"algorithm": "sac"})
    for k, (rms, mrad) in enumerate(((3.0, 4.0), (0.5, 1.0)), start=1):
        append_eval_row(run / "eval.csv", EvalRow(1000 * k, -1.0, 100.0, rms, 2 * rms, mrad, 300.0, 60.0 * k))
    summary = time_to_target.summarize(run, 0.5, 1.0)
    assert summary["steps_to_target"] == 2000 and summary["minutes_to_target"] == 2.0
    assert summary["last_orientation_mrad"] == 1.0


def test_the_algorithm_row_is_medians_not_means() -> None:
    runs = [
        {"algorithm": "ppo", "steps_to_target": steps, "minutes_to_target": minutes, "best_rms_mm": 0.1,
         "evaluated_minutes": minutes}
        for steps, minutes in ((1000, 1.0), (2000, 2.0), (9000, 9.0))
    ]  # fmt: skip
    assert time_to_target.algorithm_table(runs, "≤ 0.5 mm")[2] == "| ppo | 3 of 3 | 2.0 | 2000 | 0.100 | 2.0 |"
