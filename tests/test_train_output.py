"""What puma-train prints and draws: lines within 100 columns, the learning curve when it changes
and where its legend covers no line."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from train_helpers import NO_EVAL, SMOKE, TINY, set_args, tiny_config

from train.training.artifacts import RunPaths
from train.training.cli import main


def test_the_run_prints_lines_within_100_columns(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)  # --out runs/smoke, as a user types it
    assert main([str(SMOKE), "--out", "runs/smoke", *set_args(*TINY)]) == 0
    lines = capsys.readouterr().out.splitlines()
    evals = [k for k, line in enumerate(lines) if line.startswith("eval at ")]
    assert [lines[k].split(" (")[0] for k in evals] == ["eval at 20 steps", "eval at 40 steps"]
    for k in evals:  # the errors on the line under each evaluation's return
        assert "return" in lines[k] and "tracking RMS" in lines[k + 1] and "Σ|Δτ|" in lines[k + 1]
    assert lines[-1] == "puma-train: output in runs/smoke"
    assert max(len(line) for line in lines) <= 100, max(lines, key=len)


def test_an_evaluations_lines_fit_100_columns_with_wide_numbers() -> None:
    from train.training.artifacts import EvalRow
    from train.training.callbacks import eval_lines

    row = EvalRow(timesteps=10_000_000, mean_return=-123456.7, mean_length=2630.0, tracking_rms_mm=123456.78,
                  max_error_mm=300000.0, orientation_rms_mrad=31415.9, torque_variation_nm=12345678.0,
                  wall_s=86400.0)  # fmt: skip
    lines = eval_lines(row, best=True)
    assert lines[0] == "eval at 10000000 steps (86400 s): return -123456.7, length 2630 (new best)"
    assert lines[1] == ("  tracking RMS 123456.78 mm, max 300000.0 mm, orientation 31415.9 mrad, Σ|Δτ| 12345678 Nm")
    assert max(len(line) for line in lines) <= 100


@pytest.mark.parametrize(("override", "draws", "rows"), [("total_steps=50", 2, 2), (NO_EVAL, 1, 0)])
def test_the_learning_curve_is_drawn_at_each_evaluation_and_at_the_end_only_when_it_changed(
    tmp_path: Path, monkeypatch, override: str, draws: int, rows: int
) -> None:
    """Evaluations at 20 and 40 steps: the end of the run leaves the curve of 40 as it was drawn;
    a run with no evaluation draws its empty curve at the end."""
    import train.training.callbacks as callbacks
    import train.training.sac as sac

    drawn: list[int] = []
    real = callbacks.plot_learning_curve

    def counting(eval_rows, path, title=""):
        drawn.append(len(eval_rows))
        return real(eval_rows, path, title)

    monkeypatch.setattr(callbacks, "plot_learning_curve", counting)
    monkeypatch.setattr(sac, "plot_learning_curve", counting)
    config = tiny_config(tmp_path / "run", override)
    sac.train(replace(config, progress_bar=False), verbose=0)
    assert len(drawn) == draws and drawn[-1] == rows
    assert RunPaths(tmp_path / "run").learning_curve.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_learning_curves_legend_covers_no_line(tmp_path: Path, monkeypatch) -> None:
    """The smoke run's two evaluations: the max error runs along the top, where an "upper right"
    legend sat on it."""
    import matplotlib.figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from train.training.artifacts import EvalRow, plot_learning_curve

    made = []

    class KeptFigure(matplotlib.figure.Figure):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self)

    monkeypatch.setattr(matplotlib.figure, "Figure", KeptFigure)
    rows = [
        EvalRow(150, 26.5, 26.0, 151.19, 312.4, 86.7, 42.0, 2.0),
        EvalRow(300, 32.2, 27.0, 156.97, 317.0, 13.9, 24.0, 5.0),
    ]
    assert plot_learning_curve(rows, tmp_path / "learning_curve.png") is not None
    (fig,) = made
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    ax_rms = fig.axes[0]
    box = ax_rms.get_legend().get_window_extent(canvas.get_renderer())
    assert len(ax_rms.lines) == 2
    for line in ax_rms.lines:
        drawn = line.get_transform().transform_path(line.get_path())  # [px]
        assert not drawn.intersects_bbox(box, filled=False), f"the legend covers {line.get_label()!r}"
