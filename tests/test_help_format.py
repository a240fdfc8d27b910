"""Every command line's ``--help`` fits the terminal it is printed in, its lists and tables kept."""

from __future__ import annotations

import importlib

import pytest
from test_studies_cli import COMMANDS

from train.help_format import wrap_line

ENTRY_POINTS = ["train.evaluation.cli", "train.training.cli", "train.identify", "train.path_sets", *COMMANDS]


def test_a_table_row_wraps_under_its_second_column():
    row = "  circle           C1: one circle in 5 s; starts with a velocity jump (full speed at t = 0)"
    assert wrap_line(row, 60) == [
        "  circle           C1: one circle in 5 s; starts with a",
        "                   velocity jump (full speed at t = 0)",
    ]


def test_a_paragraph_wraps_flush_and_an_item_further_in():
    assert wrap_line("output folder: config.yaml (resolved config), model.zip", 30) == [
        "output folder: config.yaml",
        "(resolved config), model.zip",
    ]
    assert wrap_line("  baselines: osc, osc_friction, osc_observer", 24) == [
        "  baselines: osc,",
        "      osc_friction,",
        "      osc_observer",
    ]


def test_a_line_that_fits_and_a_word_longer_than_the_width_stay_whole():
    assert wrap_line("  short", 10) == ["  short"]
    assert wrap_line("see train/evaluation/user_controllers.py", 20) == ["see", "train/evaluation/user_controllers.py"]


def _help(module_name: str, columns: int, capsys, monkeypatch) -> str:
    monkeypatch.setenv("COLUMNS", str(columns))  # what argparse reads for the terminal's width
    with pytest.raises(SystemExit) as stop:
        importlib.import_module(module_name).main(["--help"])
    assert stop.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("module_name", ENTRY_POINTS)
def test_the_help_fits_80_columns_and_says_the_same_as_at_200(module_name, capsys, monkeypatch):
    narrow = _help(module_name, 80, capsys, monkeypatch)
    too_wide = [line for line in narrow.splitlines() if len(line) > 80]
    assert too_wide == []
    assert narrow.split() == _help(module_name, 200, capsys, monkeypatch).split()
