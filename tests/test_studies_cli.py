"""The studies' command lines: a bad argument is one usage line, refused before any evaluation or
training; what they write goes through a temporary file, so a failed write leaves the old file."""

from __future__ import annotations

import json
import pathlib
from pathlib import Path

import pytest
from messages import usage_line
from train_helpers import ROOT

from train.studies import ppo_sweep, print_and_write, results_table, seed_report, time_to_target, tracker_report

SEED_FOLDER = ROOT / "policies" / "sac_torque" / "seeds" / "seed_0"


def never_called(*args, **kwargs):
    raise AssertionError("evaluated or trained before refusing the argument")


@pytest.mark.parametrize(
    ("argv", "message"),
    [(["{tmp}/nope"], "{tmp}/nope: no eval.csv (a puma-train run folder or a shipped seed folder holds one)"),
     ([str(SEED_FOLDER), "--target-mm", "-1"], "--target-mm must be a finite number > 0, got -1"),
     ([str(SEED_FOLDER), "--target-mm", "nan"], "--target-mm must be a finite number > 0, got nan"),
     ([str(SEED_FOLDER), "--target-mrad", "0"], "--target-mrad must be a finite number > 0, got 0"),
     ([str(SEED_FOLDER), "--out", "{tmp}"], "--out {tmp} is a folder; give a file path")],
)  # fmt: skip
def test_time_to_target_refuses_bad_arguments_in_one_line(argv, message, tmp_path, capsys):
    argv = [a.format(tmp=tmp_path) for a in argv]
    line = usage_line(time_to_target.main, argv, capsys)
    assert line == f"python -m train.studies.time_to_target: error: {message.format(tmp=tmp_path)}"
    assert list(tmp_path.iterdir()) == []


def test_a_failed_write_leaves_the_old_table(tmp_path, monkeypatch, capsys):
    out = tmp_path / "table.md"
    out.write_text("the old table\n", encoding="utf-8")
    write_text = pathlib.Path.write_text

    def half_then_fail(self, data, *args, **kwargs):
        write_text(self, data[: len(data) // 2], *args, **kwargs)
        raise OSError("disk full")

    monkeypatch.setattr(pathlib.Path, "write_text", half_then_fail)
    with pytest.raises(OSError, match="disk full"):
        print_and_write("| a new | table |\n", out)
    monkeypatch.undo()
    assert out.read_text(encoding="utf-8") == "the old table\n"
    assert [p.name for p in tmp_path.iterdir()] == ["table.md"]  # no temporary file left


@pytest.mark.parametrize("module", [seed_report, tracker_report])
def test_the_seed_reports_refuse_a_folder_without_seeds_before_evaluating(module, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(module, "evaluate", never_called)
    prog = f"python -m {module.__name__}"
    assert usage_line(module.main, [str(tmp_path)], capsys) == f"{prog}: error: {tmp_path}: no seeds/seed_<S>/model.zip"
    (tmp_path / "a-file").write_text("")
    line = usage_line(module.main, ["--out", str(tmp_path / "a-file")], capsys)
    assert line == f"{prog}: error: --out {tmp_path / 'a-file'}: {tmp_path / 'a-file'} is a file, not a folder"


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs a folder no one can write into: /proc")
def test_a_study_refuses_a_path_in_a_folder_it_cannot_write_into_before_measuring(capsys, monkeypatch):
    monkeypatch.setattr(tracker_report, "evaluate", never_called)
    line = usage_line(time_to_target.main, [str(SEED_FOLDER), "--out", "/proc/t.md"], capsys)
    assert line.startswith("python -m train.studies.time_to_target: error: --out /proc/t.md: cannot write into /proc (")
    line = usage_line(tracker_report.main, ["--out", "/proc/r"], capsys)
    assert line.startswith("python -m train.studies.tracker_report: error: --out /proc/r: cannot write into /proc (")


def test_seed_curves_refuse_a_folder_path_and_a_folder_without_seeds(tmp_path, capsys):
    line = usage_line(seed_report.main, ["--curves", str(tmp_path)], capsys)
    assert line == f"python -m train.studies.seed_report: error: --curves {tmp_path} is a folder; give a file path"
    line = usage_line(seed_report.main, [str(tmp_path), "--curves", str(tmp_path / "c.png")], capsys)
    assert line == f"python -m train.studies.seed_report: error: {tmp_path}: no seeds/seed_<S>/eval.csv to draw"
    assert list(tmp_path.iterdir()) == []


def test_ppo_sweep_checks_its_table_path_and_budget_before_training(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(ppo_sweep, "train_row", never_called)
    line = usage_line(ppo_sweep.main, ["--table", str(tmp_path)], capsys)
    assert line == f"python -m train.studies.ppo_sweep: error: --table {tmp_path} is a folder; give a file path"
    assert "--minutes must be > 0" in usage_line(ppo_sweep.main, ["--minutes", "nan"], capsys)
    line = usage_line(ppo_sweep.main, ["--config", str(tmp_path / "no.yaml")], capsys)
    assert line == f"python -m train.studies.ppo_sweep: error: --config {tmp_path / 'no.yaml'}: no such file"


def test_ppo_sweep_defaults_to_the_shipped_config_from_any_folder(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    seen = []
    monkeypatch.setattr(ppo_sweep, "train_row", lambda config, *rest: seen.append(config) or 0)
    monkeypatch.setattr(ppo_sweep, "table", lambda rows, out: "")
    assert ppo_sweep.main(["--rows", "shipped", "--minutes", "1"]) == 0
    assert len(seen) == 1 and seen[0].is_absolute() and seen[0].is_file() and seen[0].name == "ppo_torque.yaml"


def test_results_table_names_a_file_that_is_no_scorecard(tmp_path, capsys):
    path = tmp_path / "notes.md"
    path.write_text("# not JSON\n", encoding="utf-8")
    line = usage_line(results_table.main, [str(path)], capsys)
    assert line.startswith(f"python -m train.studies.results_table: error: {path}: not a puma-eval scorecard.json (")
    missing = tmp_path / "nope.json"
    line = usage_line(results_table.main, [str(missing)], capsys)
    assert (
        line == f"python -m train.studies.results_table: error: {missing}: cannot read it (No such file or directory)"
    )


def test_reward_terms_refuses_an_unknown_controller_before_any_episode(capsys, monkeypatch):
    from train.studies import reward_terms

    monkeypatch.setattr(reward_terms, "run_episode", never_called)
    line = usage_line(reward_terms.main, ["--controllers", "osc", "nope"], capsys)
    assert line.startswith("python -m train.studies.reward_terms: error: unknown controller(s) nope; valid: osc, ")
    assert "sac_torque" in line  # the shipped policies are valid names too


@pytest.mark.parametrize("module_name", ["eval_speed", "training_profile"])
def test_profiles_default_to_the_shipped_files_and_name_a_missing_config(module_name, tmp_path, capsys, monkeypatch):
    import importlib

    module = importlib.import_module(f"train.studies.{module_name}")
    monkeypatch.chdir(tmp_path)  # the defaults do not depend on the folder it runs from
    defaults = {a.dest: a.default for a in _parser_actions(module)}
    assert Path(defaults["config"]).is_absolute() and Path(defaults["config"]).is_file()
    argv = ["--config", "nope.yaml"] if module_name == "eval_speed" else ["nope.yaml"]
    line = usage_line(module.main, argv, capsys)
    assert (
        line == f"python -m train.studies.{module_name}: error: nope.yaml: cannot read it (No such file or directory)"
    )


def _parser_actions(module):
    """The actions of the parser ``module.main`` builds, caught as it parses ``--help``."""
    import argparse

    caught = []
    real = argparse.ArgumentParser.parse_args

    def parse(self, args=None, namespace=None):
        caught.extend(self._actions)
        return real(self, args, namespace)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(argparse.ArgumentParser, "parse_args", parse)
        with pytest.raises(SystemExit):
            module.main(["--help"])
    return caught


COMMANDS = [
    *(f"benchmarks.{m}" for m in ("__main__", "cores", "eval_batches", "eval_revisions", "memory", "mpc_call",
                                  "mpc_variants", "nominal_model", "observer_variants", "python_cost",
                                  "pumasim.__main__")),
    *(f"train.studies.{m}" for m in ("compare_scorecards", "eval_speed", "observation_scales", "plant_ratios",
                                     "ppo_sweep", "results_table", "reward_terms", "seed_report", "time_to_target",
                                     "tracker_report", "training_profile")),
]  # fmt: skip


@pytest.mark.parametrize("module_name", COMMANDS)
def test_every_measurement_commands_help_says_what_each_argument_is(module_name, capsys):
    import importlib

    actions = _parser_actions(importlib.import_module(module_name))
    assert [a.dest for a in actions if not a.help] == []
    assert capsys.readouterr().out.startswith(f"usage: python -m {module_name.removesuffix('.__main__')} ")


def test_seed_reports_help_names_every_file_it_writes(capsys):
    with pytest.raises(SystemExit):
        seed_report.main(["--help"])
    assert "folder for seed_report.json, seed_report.md and learned.md" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize(
    ("record", "missing"),
    [({"controller": "osc"}, "scenario"), ({"controller": "osc", "scenario": "circle"}, "max_position_error_mm")],
)
def test_the_results_table_names_a_record_that_lacks_a_key_it_reads(record, missing, tmp_path, capsys):
    # Before: a KeyError traceback.
    scorecard = tmp_path / "scorecard.json"
    scorecard.write_text(json.dumps([{"controller": "pd", "scenario": "nominal", "rms_position_error_mm": 1.0,
                                      "torque_variation_nm": 2.0}, record]))  # fmt: skip
    line = usage_line(results_table.main, [str(scorecard)], capsys)
    prog = "python -m train.studies.results_table"
    assert line == f"{prog}: error: {scorecard}: record 1 (controller 'osc') has no {missing!r}"


def test_the_results_table_is_the_mean_over_seeds_best_c4_first(tmp_path, capsys):
    def record(controller: str, seed: int, scenario: str, value: float) -> dict:
        keys = ("rms_position_error_mm", "max_position_error_mm", "torque_variation_nm")
        return {"controller": controller, "seed": seed, "scenario": scenario, **dict.fromkeys(keys, value)}

    records = [record("mpc", 0, "payload", 0.2)]  # no C4 run: last
    records += [record("pd", s, "nominal", v) for s, v in ((0, 1.0), (1, 5.0))]
    records += [record("osc", s, "nominal", v) for s, v in ((0, 0.5), (1, 0.7), (2, 3.0))]
    records += [record("osc", 0, "circle", 4.0)]
    scorecard = tmp_path / "scorecard.json"
    scorecard.write_text(json.dumps(records), encoding="utf-8")
    assert results_table.main([str(scorecard)]) == 0
    assert capsys.readouterr().out.splitlines()[2:] == [
        "| `osc` | 1.400 | – | – | 4.00 | 1 |",
        "| `pd` | 3.000 | – | – | – | 3 |",
        "| `mpc` | – | 0.200 | – | – | – |",
    ]
