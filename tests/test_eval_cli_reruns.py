"""puma-eval into a folder an earlier run wrote (its figures this run does not draw removed), cut
short while it draws its figures (the drawn ones named), a figure it cannot write (named), and its
output's reader gone away before or after the run."""

from __future__ import annotations

import os
import subprocess
import sys

from eval_runs import run

from train.evaluation import figures

QUICK = ["--controllers", "osc", "--scenarios", "circle", "--no-progress"]


def test_an_earlier_runs_figures_this_run_does_not_draw_are_removed(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    for name in ("b1_joint_angles.png", "c3_kp_sweep.png", "comparison.png"):
        (out / name).write_bytes(b"an earlier run's")
    (out / "notes.txt").write_text("mine")
    code, stdout, _ = run([*QUICK, "--out", str(out)], capsys)
    assert code == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "comparison.png", "notes.txt", "scorecard.csv", "scorecard.json", "scorecard.md",
    ]  # fmt: skip
    assert (out / "comparison.png").read_bytes().startswith(b"\x89PNG")  # this run's
    assert "removed an earlier run's b1_joint_angles.png, c3_kp_sweep.png: not drawn by this run" in stdout


def test_ctrl_c_while_the_figures_are_drawn_names_those_drawn(tmp_path, capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(figures, "b2c_move", interrupted)  # the second lab figure, after B1
    out = tmp_path / "out"
    code, _, err = run([*QUICK, "--figures", "--out", str(out)], capsys)
    assert code == 130
    assert err.endswith(f"wrote scorecard.json, scorecard.csv, scorecard.md, b1_joint_angles.png to {out} before\n")
    assert (out / "b1_joint_angles.png").is_file()


def test_a_figure_that_cannot_be_written_is_named(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "comparison.png").mkdir(parents=True)  # a folder where the figure goes
    code, _, err = run([*QUICK, "--out", str(out)], capsys)
    assert code == 2
    assert err == f"puma-eval: error: cannot write {out / 'comparison.png'} (Is a directory)\n"


def _closed_stdout(argv: list[str], out, unbuffered: bool) -> tuple[int, str]:
    """puma-eval ARGV --out OUT with its stdout's reader gone from the start (``| head -0``)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = "1"
    cmd = [sys.executable, "-m", "train.evaluation", *argv, "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    assert proc.stdout is not None
    proc.stdout.close()
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err.decode()


def test_a_reader_gone_after_the_run_leaves_the_files_and_no_error_at_the_exit(tmp_path):
    code, err = _closed_stdout([*QUICK, "--no-figures"], tmp_path / "out", unbuffered=False)
    assert (code, err) == (0, "")  # before: "Exception ignored ... BrokenPipeError" at the exit's flush, 120
    assert (tmp_path / "out" / "scorecard.json").is_file()


def test_a_reader_gone_before_the_run_runs_nothing_and_says_so(tmp_path):
    argv = ["--controllers", "sac_torque", "--scenarios", "circle", "--no-progress", "--no-figures"]
    code, err = _closed_stdout(argv, tmp_path / "out", unbuffered=True)  # its policy's line meets the closed pipe
    assert code == 1
    assert err == "puma-eval: error: the reader of its output went away before the run began; nothing was run\n"
    assert not (tmp_path / "out").exists()
