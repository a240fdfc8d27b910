"""puma-eval's terminal summary: one line per controller, best first, within 100 columns."""

from __future__ import annotations

import json
import os
import shutil
import sys
from pathlib import Path

import pytest

from train.evaluation.summary import _fit, format_summary


def test_the_summary_fits_100_columns_and_names_the_scorecard():
    rows = [
        {"controller": name, "scenario": scenario, "seed": 0, "rms_position_error_mm": rms,
         "max_position_error_mm": 3 * rms, "saturated_fraction": 0.01, "terminated": False}
        for name, rms in (("a_controller_with_a_very_long_name_indeed", 2.0), ("osc", 0.5))
        for scenario in ("nominal", "circle")
    ]  # fmt: skip
    rows.append({**rows[-1], "scenario": "unseen_paths", "worst_max_position_error_mm": 5.0,
                 "largest_max_position_error_mm": 9.0, "paths": 24,
                 "terminated_paths": 2, "terminated": True})  # fmt: skip
    text = format_summary(rows, "/a/folder/scorecard.md")
    lines = text.splitlines()
    assert max(len(line) for line in lines) <= 100
    assert lines[2].split()[:2] == ["1", "osc"]  # best first
    assert lines[3].split()[:2] == ["2*", "a_controller_…_name_indeed"]  # played fewer: *; cut in the middle
    assert lines[2].split()[-1] == "2/26" and "9.00" in lines[2]  # 2 of 2 + 24 episodes; the worst path's max
    assert lines[-5:] == [
        "ranked by mean RMS over 3 scenario(s), seed(s) 0",
        "  * a_controller_with_a_very_long_name_indeed over 2 of them only: circle, nominal",
        "names cut above, whole:",
        " 2  a_controller_with_a_very_long_name_indeed",
        "full scorecard: /a/folder/scorecard.md",
    ]
    assert "only" not in format_summary([row for row in rows if row["scenario"] != "unseen_paths"])


def _summary_rows(names: list[str], scenario: str) -> list[dict]:
    return [
        {"controller": name, "scenario": scenario, "seed": 0, "rms_position_error_mm": 1.0 + i,
         "max_position_error_mm": 2.0, "saturated_fraction": 0.0, "terminated": False}
        for i, name in enumerate(names)
    ]  # fmt: skip


def test_the_summary_gives_a_long_name_the_room_the_other_column_leaves():
    # A model-named controller and a long scenario name, each whole where the other column has room.
    lines = format_summary(_summary_rows(["jacobian_transpose@pumasim", "osc"], "pumasim")).splitlines()
    assert lines[2].split()[1] == "jacobian_transpose@pumasim" and "  pumasim  " in lines[2]
    lines = format_summary(_summary_rows(["osc_observer", "osc"], "pumasim_tracker")).splitlines()
    assert lines[2].split()[4] == "pumasim_tracker"
    both = format_summary(_summary_rows(["osc_observer@pumasim", "jacobian_transpose@pumasim"], "pumasim_tracker"))
    lines = both.splitlines()  # too narrow for both: the one name is cut, not the scenario of every row
    assert [line.split()[1] for line in lines[2:4]] == ["osc_observer@pumasim", "jacobian_tran…@pumasim"]
    assert lines[2].split()[4] == lines[3].split()[4] == "pumasim_tracker"
    wide = format_summary(_summary_rows(["a" * 30, "b" * 20], "c" * 30)).splitlines()
    assert max(map(len, wide)) <= 100
    assert wide[2].split()[1] == "a" * 13 + "…" + "a" * 12 and wide[2].split()[4] == "c" * 5 + "…" + "c" * 5


def test_the_summary_of_no_records_is_its_header():
    # Before: the column widths took max() of an unpacked empty list, a TypeError for no rows.
    lines = format_summary([], "/a/scorecard.md").splitlines()
    assert lines[0].split()[:3] == ["#", "controller", "mean"] and max(map(len, lines)) <= 100
    assert lines[2:] == ["ranked by mean RMS over 0 scenario(s), seed(s) ", "full scorecard: /a/scorecard.md"]


def test_the_summary_gives_a_long_scenario_the_room_short_names_leave():
    # Before: every split cut the scenario, so the tie went to the widest name column (26) for names
    # of 12: the scenario was cut to 11 columns (figure_eig…) with 14 blank ones beside the names.
    rows = _summary_rows(["osc", "osc_observer"], "figure_eight_slow_and_wide_variant")
    lines = format_summary(rows).splitlines()
    assert lines[0].startswith(" #  controller     mean RMS")  # the names' column as wide as osc_observer
    assert [line.split()[4] for line in lines[2:4]] == ["figure_eight…wide_variant"] * 2
    assert max(map(len, lines)) <= 100


def test_the_summary_cuts_a_model_file_keeping_the_controller_and_the_files_name():
    names = ["osc_observer@docs/results/identified/model.yaml", "osc@docs/results/identified/model.yaml"]
    lines = format_summary(_summary_rows(names, "pumasim")).splitlines()
    assert [line.split()[1] for line in lines[2:4]] == ["osc_observer@…/model.yaml", "osc@…identified/model.yaml"]
    assert max(map(len, lines)) <= 100


def test_two_long_names_that_differ_at_their_end_stay_apart_and_are_given_whole():
    # Before: both read my_experimental_controlle… (cut at the end).
    names = ["my_experimental_controllers.py:TaskPD", "my_experimental_controllers.py:TaskPD2"]
    lines = format_summary(_summary_rows(names, "configs/trajectories/word.yaml+0.5kg")).splitlines()
    shown = [line.split()[1] for line in lines[2:4]]
    assert shown[0] != shown[1] and [name.split(":")[-1] for name in shown] == ["TaskPD", "TaskPD2"]
    assert lines[-5:-2] == ["names cut above, whole:", f" 1  {names[0]}", f" 2  {names[1]}"]
    assert lines[-2:] == ["scenarios cut above, whole:", "    configs/trajectories/word.yaml+0.5kg"]
    assert max(map(len, lines)) <= 100


def test_a_controller_whose_episode_ended_early_ranks_after_those_that_finished():
    # Before: an arm that fell after 19 of 20 s ranked first on the RMS of the steps it ran.
    rows = _summary_rows(["fell", "finished"], "nominal")
    rows[0]["terminated"] = True  # and its RMS (1.0) is below the other's (2.0)
    lines = format_summary(rows).splitlines()
    assert [line.split()[1] for line in lines[2:4]] == ["finished", "fell"]
    assert lines[3].split()[-1] == "1/1"


def test_a_scenario_name_cut_in_the_table_is_given_whole_under_it():
    long = "configs/trajectories/word.yaml [payload 0.5 kg]"
    names = ["computed_torque", "jacobian_transpose", "osc_observer"]
    lines = format_summary(_summary_rows(names, long)).splitlines()
    assert all(len(line) <= 100 for line in lines)
    assert long not in lines[2]  # cut in the table (the columns share the width)
    assert lines[-2:] == ["scenarios cut above, whole:", f"    {long}"]


def test_the_summary_ranks_by_mean_rms_and_names_each_controllers_worst_scenario():
    rows = [
        {**row, "controller": name, "rms_position_error_mm": rms}
        for name, by_scenario in (("a", {"circle": 1.0, "nominal": 3.0}), ("b", {"circle": 2.5, "nominal": 2.5}))
        for scenario, rms in by_scenario.items()
        for row in _summary_rows([name], scenario)
    ]
    lines = format_summary(rows).splitlines()
    assert [line.split()[:6] for line in lines[2:4]] == [
        ["1", "a", "2.000", "3.000", "nominal", "2.00"],  # a's mean (2.0) is below b's, its worst above
        ["2", "b", "2.500", "2.500", "circle", "2.00"],
    ]


def test_a_cut_name_keeps_its_end_where_that_leaves_4_characters_before_it():
    assert _fit("abcdefghij:WXYZ", 10) == "abcd…:WXYZ"
    assert _fit("abcdefghij:VWXYZ", 10) == "abcde…WXYZ"  # 3 before ":VWXYZ": cut in the middle instead


def test_a_narrow_terminal_gets_the_same_rows_in_narrower_columns():
    records = json.loads((Path(__file__).resolve().parents[1] / "docs/results/scorecard.json").read_text())
    wide = format_summary(records, "runs/eval-1/scorecard.md").splitlines()
    end = wide.index(next(line for line in wide if line.startswith("ranked by")))
    for width in (80, 64):
        narrow = format_summary(records, "runs/eval-1/scorecard.md", width).splitlines()
        assert max(map(len, narrow)) <= width
        assert narrow[0].split() == ["#", "controller", "mean", "worst", "in", "scenario", "worst", "sat.", "ended"]
        assert narrow[1].split() == ["RMS", "RMS", "max", "early"] and narrow[2].split() == ["[mm]"] * 3 + ["[%]"]
        rows = narrow[3 : 3 + end - 2]
        numbers = [2, 3, 5, 6, 7]  # mean, worst, worst max, saturated, ended early: as in the wide table
        assert [[line.split()[k] for k in numbers] for line in rows] == [
            [line.split()[k] for k in numbers] for line in wide[2:end]
        ]
        assert narrow[3 + end - 2].startswith("ranked by") and narrow[-1] == "full scorecard: runs/eval-1/scorecard.md"


@pytest.mark.parametrize(
    ("tty", "columns", "width"), [(False, 80, 100), (True, 80, 80), (True, 200, 100), (True, 40, 64)]
)
def test_the_width_is_a_terminals_down_to_the_narrow_tables_least(tty, columns, width, monkeypatch):
    from train.evaluation import summary

    monkeypatch.setattr(sys.stdout, "isatty", lambda: tty, raising=False)
    monkeypatch.setattr(shutil, "get_terminal_size", lambda fallback=(80, 24): os.terminal_size((columns, 24)))
    assert summary.terminal_width() == width


def test_the_narrow_table_widens_a_column_for_a_wide_number_at_the_names_cost():
    # Before: fixed 7-column numbers; 1234.500 mm and 9999/10000 episodes pushed their rows past the width.
    rows = [
        {"controller": "jacobian_transpose", "scenario": "unseen_paths", "seed": 0, "rms_position_error_mm": 1234.5,
         "max_position_error_mm": 3.0, "saturated_fraction": 0.0, "terminated": True, "paths": 10000,
         "terminated_paths": 9999, "worst_max_position_error_mm": 5.0, "largest_max_position_error_mm": 9.0},
        {**_summary_rows(["osc"], "unseen_paths")[0]},
    ]  # fmt: skip
    lines = format_summary(rows, "x/scorecard.md", 80).splitlines()
    assert max(map(len, lines)) <= 80
    table = lines[3:5]
    assert [line.split()[2:4] for line in table] == [["1.000", "1.000"], ["1234.500", "1234.500"]]
    assert table[0].endswith("0/1") and table[1].endswith("9999/10000") and len(table[0]) == len(table[1])
