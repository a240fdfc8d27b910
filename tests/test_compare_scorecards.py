"""python -m train.studies.compare_scorecards: two scorecards row by row."""

from __future__ import annotations

import json

from train.studies import compare_scorecards


def write(path, records):
    path.write_text(json.dumps(records))
    return path


def test_values_equal_to_three_digits_pass_and_a_difference_is_named(tmp_path, capsys):
    base = {"controller": "osc", "scenario": "nominal", "seed": 0, "rms_position_error_mm": 0.50088, "steps": 2000,
            "wall_s": 1.0}  # fmt: skip
    old = write(tmp_path / "old.json", [base])
    near = write(tmp_path / "near.json", [{**base, "rms_position_error_mm": 0.50091, "wall_s": 9.0}])
    assert compare_scorecards.main([str(old), str(near)]) == 0
    out = capsys.readouterr().out
    assert "1 rows in both; 5 values (wall_s left out)" in out
    assert "equal bit for bit: 4; equal to 3 significant digits: 5" in out
    far = write(tmp_path / "far.json", [{**base, "rms_position_error_mm": 0.52}])
    assert compare_scorecards.main([str(old), str(far)]) == 1
    assert "('osc', 'nominal', 0) rms_position_error_mm: 0.50088 -> 0.52" in capsys.readouterr().out


def test_a_missing_row_and_a_file_that_is_no_scorecard(tmp_path, capsys):
    row = {"controller": "osc", "scenario": "nominal", "seed": 0}
    old = write(tmp_path / "old.json", [row, {**row, "seed": 1}])
    new = write(tmp_path / "new.json", [row])
    assert compare_scorecards.main([str(old), str(new)]) == 1
    assert "only in OLD: ('osc', 'nominal', 1)" in capsys.readouterr().out
    bad = write(tmp_path / "bad.json", {"a": 1})
    assert compare_scorecards.main([str(old), str(bad)]) == 2
    assert (
        capsys.readouterr().err
        == f"compare_scorecards: error: {bad}: not a puma-eval scorecard.json (a list of records)\n"
    )
    assert compare_scorecards.main([str(old), str(tmp_path / "nope.json")]) == 2
    assert capsys.readouterr().err == (
        f"compare_scorecards: error: {tmp_path / 'nope.json'}: cannot read it (No such file or directory)\n"
    )


def test_digits_are_significant_digits_not_decimals(tmp_path, capsys):
    base = {"controller": "osc", "scenario": "nominal", "seed": 0, "rms_position_error_mm": 0.50012,
            "torque_variation_nm": 1234.1}  # fmt: skip
    old = write(tmp_path / "old.json", [base])
    new = write(tmp_path / "new.json", [{**base, "rms_position_error_mm": 0.50041, "torque_variation_nm": 1234.4}])
    assert compare_scorecards.main([str(old), str(new)]) == 0
    assert "equal bit for bit: 3; equal to 3 significant digits: 5" in capsys.readouterr().out
    assert compare_scorecards.main([str(old), str(new), "--digits", "4"]) == 1
    out = capsys.readouterr().out
    assert "rms_position_error_mm: 0.50012 -> 0.50041" in out and "torque_variation_nm" not in out


def test_a_row_only_in_new_and_a_value_only_in_old_are_differences(tmp_path, capsys):
    row = {"controller": "osc", "scenario": "nominal", "seed": 0}
    old = write(tmp_path / "old.json", [{**row, "max_position_error_mm": 0.5}])
    new = write(tmp_path / "new.json", [row, {**row, "scenario": "payload"}])
    assert compare_scorecards.main([str(old), str(new)]) == 1
    out = capsys.readouterr().out
    assert "only in NEW: ('osc', 'payload', 0)" in out
    assert "('osc', 'nominal', 0) max_position_error_mm: 0.5 -> None" in out
