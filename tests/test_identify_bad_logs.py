"""``puma-identify`` on logs it cannot use (the shipped log's step, edited): one line naming the
problem, and no model file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from step_logs import STEP_ROW, edited_log, write_short_log

from puma_env.identification.log import COLUMNS, MAX_RATE_DRIFT, rate_drift, read_step_log
from train.identify import main


@pytest.fixture(scope="module")
def short_log(tmp_path_factory) -> Path:
    return write_short_log(tmp_path_factory.mktemp("log") / "step.tsv")


def _drop_columns(count):
    def edit(rows):
        rows[3] = rows[3][:count]

    return edit


def _cell(text):
    def edit(rows):
        rows[7][5] = text

    return edit


def _time_from_row(row):
    def edit(rows):
        rows[20][0] = rows[row][0]

    return edit


def _five_rows(rows):
    del rows[5:]


def _tool_turned_back(rows):
    """The tip columns of a tool pointing back through the wrist: the fit's l3 is -0.16 m, a2 and d4
    are the PUMA's."""
    for row in rows:
        x, y, q123 = float(row[13]), float(row[14]), sum(float(v) for v in row[1:4])
        row[13:15] = [f"{x - 0.32 * np.sin(q123):.6f}", f"{y - 0.32 * np.cos(q123):.6f}"]


def _frozen(columns: slice):
    """Every row's ``columns`` those of the first row: q_d (7-9) that never changes, q and dq (1-6) of
    joints that never move."""

    def edit(rows):
        first = rows[0][columns]
        for row in rows:
            row[columns] = first

    return edit


def _dq3_zeroed(rows):
    for row in rows:
        row[6] = "0.000000"


def _column_left_out(column):
    def edit(rows):
        for row in rows:
            del row[column]

    return edit


def _cell_left_out(rows):
    del rows[7][5]


def _torque_sign_flipped(rows):
    for row in rows:
        row[11] = f"{-float(row[11]):.6f}"


def _no_torque(rows):
    for row in rows:
        row[10:13] = ["0.000000"] * 3


def _ends_in_the_fit_window(rows):
    del rows[STEP_ROW + 50 :]  # 0.1 s after the step


def _saturated(rows):
    for row in rows:
        row[10:13] = ["500.0"] * 3  # beyond every joint's torque limit


def _comment_first(rows):
    rows.insert(0, ["# a comment"])


def _comment_inside(rows):
    rows.insert(20, ["% the set point steps below"])


def _huge_torque(rows):
    for row in rows:
        row[10] = "1e300"


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (_drop_columns(12), "row 4 has 12 columns, the format needs at least 19"),
        (
            _drop_columns(18),
            f"row 4 has 18 columns, the format needs at least 19 ({', '.join(COLUMNS)}); missing from 'dalpha' on",
        ),
        (_cell("nan"), "row 8, column 5 (dq2) is 'nan', not a finite number"),
        (_cell("inf"), "row 8, column 5 (dq2) is 'inf', not a finite number"),
        (_time_from_row(10), "time must increase from row to row, but row 21"),
        (_time_from_row(19), "time must increase from row to row, but row 21 has t = 496.644379 after t = 496.644379"),
        (_five_rows, "bad.tsv: 5 rows; a log needs at least 10"),
        (_frozen(slice(1, 7)), "too little excitation: the tip columns cannot tell the link lengths apart"),
        (
            _tool_turned_back,
            "the tip columns give no PUMA geometry (a2, d4 > 0, l3 >= 0): fitted PumaGeometry(a2=0.43178",
        ),
        (_frozen(slice(7, 10)), "too little excitation: the set point q_d never changes"),
        (_dq3_zeroed, "column 6 (dq3) is not the rate of column 3 (q3): its integral drifts from q by "),
        (_column_left_out(2), "column 4 (dq1) is not the rate of column 1 (q1): "),
        (_column_left_out(5), "column 5 (dq2) is not the rate of column 2 (q2): "),
        (_cell_left_out, "row 8 has 21 columns where row 1 has 22: every row must have the same columns"),
        (_torque_sign_flipped, "joint 2's torque fits the log's law with kp -"),  # its PD law's kp, negated
        (_no_torque, "joint 1's torque fits the log's law with kp "),
        (_ends_in_the_fit_window, "the log ends 0.0987 s after the step (t = 496.9102 s), within the 0.25 s fit"),
        (_saturated, "too little excitation: joint 1's torque is below its limit"),
        (_huge_torque, "the fits fail on this log"),
        (_comment_first, "bad.tsv: line 1 is a comment ('# a comment'); the course simulator's format has no comment"),
        (_comment_inside, "bad.tsv: line 21 is a comment ('% the set point steps below'); the course simulator's"),
    ],
)
def test_a_log_it_cannot_use_gets_one_line(edit, message, short_log, tmp_path, capsys):
    path = edited_log(tmp_path, short_log, edit)
    assert main([str(path), "--out", str(tmp_path / "model.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("puma-identify: error: ") and message in err, err
    assert "np.float64" not in err
    assert not (tmp_path / "model.yaml").exists()


def _printed_to(decimals: int):
    def edit(rows):
        for row in rows:
            row[1:7] = [f"{float(v):.{decimals}f}" for v in row[1:7]]

    return edit


def _every(k: int):
    def edit(rows):
        rows[:] = rows[::k]

    return edit


def _dq_lagging(lag: float):
    def edit(rows):
        """dq through a first-order lag of ``lag`` seconds, as a filtered velocity reads."""
        dt = float(rows[1][0]) - float(rows[0][0])
        state = [float(v) for v in rows[0][4:7]]
        for row in rows:
            state = [s + dt / (lag + dt) * (float(v) - s) for s, v in zip(state, row[4:7], strict=True)]
            row[4:7] = [f"{s:.6f}" for s in state]

    return edit


@pytest.mark.parametrize(
    ("edit", "most"),
    [(lambda rows: None, 0.01), (_printed_to(3), 0.1), (_every(20), 0.1), (_dq_lagging(0.005), 0.1)],
    ids=["as-shipped", "q-and-dq-to-1e-3", "every-40-ms", "dq-lagging-5-ms"],
)
def test_the_rate_check_takes_a_coarse_or_filtered_log_and_refuses_a_shifted_one(edit, most, short_log, tmp_path):
    """What ``MAX_RATE_DRIFT`` rests on: dq's integral drifts from q by at most ``most`` of the
    travel in a log printed coarser, logged slower or filtered, and by far more with a column left out."""
    log = read_step_log(edited_log(tmp_path, short_log, edit))
    assert np.all(rate_drift(log.time, log.q, log.dq) <= most)
    assert most < MAX_RATE_DRIFT
    for column in range(1, 7):
        rows = [line.split("\t") for line in short_log.read_text().splitlines()]
        for row in rows:
            del row[column]
        shifted = np.array([[float(v) for v in row[:7]] for row in rows])
        drifts = rate_drift(shifted[:, 0], shifted[:, 1:4], shifted[:, 4:7])
        assert drifts.max() > 1.5 * MAX_RATE_DRIFT, column


def test_a_p_law_is_identified_though_its_kv_fits_a_little_below_zero(short_log, tmp_path, capsys):
    """The log's torque less its law's damping (kv 40 Nm s/rad: ``identify.txt``): a P law, whose
    kv fits to 0 within its errors, on either side."""

    def p_law(rows):
        for row in rows:
            row[10:13] = [f"{float(tau) + 40.0 * float(dq):.6f}" for tau, dq in zip(row[10:13], row[4:7], strict=True)]

    out = tmp_path / "model.yaml"
    assert main([str(edited_log(tmp_path, short_log, p_law)), "--out", str(out)]) == 0, capsys.readouterr().err
    assert out.is_file()


@pytest.mark.parametrize(
    ("seconds", "held"),
    [
        ("0.001", "0 rows after the step (one every 2.0142 ms)"),
        ("0.05", "25 rows after the step (one every 2.0142 ms), in which joint 1 moves 0.0027 rad in 23 moving rows"),
    ],
)
def test_a_fit_window_too_short_is_named_with_the_shortest_that_holds_enough(
    seconds, held, short_log, tmp_path, capsys
):
    # Before: "joint 1 moves too little: 0 rad, 0 moving rows", as if the log were what is short.
    out = tmp_path / "model.yaml"
    assert main([str(short_log), "--out", str(out), "--fit-seconds", seconds]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"puma-identify: error: --fit-seconds {seconds} is too short: the fit window holds {held}; the fit needs "
        "0.01 rad and 20 moving rows per joint, which the shortest window holds: --fit-seconds 0.0826\n"
    )
    assert not out.exists()
    # The shortest it names is the shortest: a row less (41 rows of 2.0142 ms: 0.0826 s) is refused.
    assert main([str(short_log), "--out", str(out), "--fit-seconds", "0.0806"]) == 2
    assert "holds 40 rows after the step" in capsys.readouterr().err
    assert main([str(short_log), "--out", str(out), "--fit-seconds", "0.0826"]) == 0
    assert out.is_file()
