"""puma-eval's comparison figure as a user reads it: a style per controller, the legend and the zoom
clear of what they would cover."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba

from train.evaluation import figures
from train.evaluation import specs as controller_specs
from train.evaluation.scenarios import SCENARIOS


@pytest.fixture
def drawn(monkeypatch, tmp_path):
    """Draws the comparison of ``logs``; returns the figure, laid out as saved, and its renderer."""
    made = []

    class KeptFigure(figures.Figure):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self)

    monkeypatch.setattr(figures, "Figure", KeptFigure)

    def draw(logs):
        figures.comparison(logs, SCENARIOS["circle"], tmp_path / "comparison.png")
        fig = made[-1]
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        return fig, canvas.get_renderer()

    return draw


def episode(name: str, path: np.ndarray, offset: float = 1e-3) -> SimpleNamespace:
    t = np.linspace(0.0, 5.0, len(path))
    return SimpleNamespace(controller=name, seed=0, t=t, x=path + offset, x_desired=path,
                           position_error=np.full(len(path), offset), terminated=False)  # fmt: skip


def circle() -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, 400)
    return np.column_stack([0.6 + 0.2 * np.cos(t), 0.35 + 0.2 * np.sin(t), np.zeros_like(t)])  # C1's circle


def word() -> np.ndarray:
    """A path 0.38 m wide and 0.1 m high, up and down across it, as configs/trajectories/word.yaml's."""
    x = np.linspace(0.4, 0.78, 1200)
    y = 0.33 + 0.05 * np.sign(np.sin(2.0 * np.pi * 12 * (x - 0.4) / 0.38)) * np.abs(np.sin(40.0 * x))
    return np.column_stack([x, y, np.zeros_like(x)])


def test_every_controller_gets_its_own_colour_and_line_style():
    assert figures.line_styles(10) == [(f"C{k}", "-") for k in range(10)]  # the default run's ten as before
    for count in (17, 20, 45, 100):
        styles = figures.line_styles(count)
        assert len({(to_rgba(color), str(style)) for color, style in styles}) == count, count
    assert len({to_rgba(color) for color, _ in figures.line_styles(20)}) == 20  # tab20's twenty colours


def test_seventeen_controllers_are_told_apart_in_both_panels(drawn):
    names = [f"controller_{k}" for k in range(17)]
    fig, _ = drawn([episode(name, circle(), 1e-3 * (1 + k)) for k, name in enumerate(names)])
    ax_xy, ax_e = fig.axes[:2]
    for ax in (ax_xy, ax_e):
        lines = [line for line in ax.lines if line.get_label() != "desired"]
        assert len(lines) == 17
        assert len({(to_rgba(line.get_color()), line.get_linestyle()) for line in lines}) == 17
    assert "colours and line styles as in the legend on the left" in ax_e.get_title()
    legend = [text.get_text().split(" (")[0] for text in ax_xy.get_legend().get_texts()]
    assert legend == ["desired", *names]


@pytest.mark.parametrize("path", [word, circle])
def test_the_legend_clears_the_x_label_and_the_zoom_the_paths(drawn, path):
    fig, renderer = drawn([episode("osc", path(), 3e-4), episode("osc_observer", path(), 2e-5)])
    ax_xy = fig.axes[0]
    legend = ax_xy.get_legend().get_window_extent(renderer)
    assert not legend.overlaps(ax_xy.xaxis.get_tightbbox(renderer)), "the legend is drawn over the x label"
    (inset,) = ax_xy.child_axes
    box = inset.get_tightbbox(renderer)  # the inset, its tick labels and title [px]
    points = np.vstack([ax_xy.transData.transform(line.get_xydata()) for line in ax_xy.lines])  # [px]
    inside = (points[:, 0] >= box.x0) & (points[:, 0] <= box.x1) & (points[:, 1] >= box.y0) & (points[:, 1] <= box.y1)
    assert not inside.any(), "the zoom covers the path"
    title = ax_xy.title.get_window_extent(renderer)
    assert not title.overlaps(zoom_label(inset).get_window_extent(renderer)), "the zoom's title is on the axes' title"


def zoom_label(inset):
    """The text naming the zoom: its title above the axes, its x label inside them."""
    (label,) = [text for text in (inset.title, inset.xaxis.label) if text.get_text()]
    return label


def line() -> np.ndarray:
    """A straight path along x, as the line preset's: no height at all."""
    x = np.linspace(0.4, 0.8, 400)
    return np.column_stack([x, np.full_like(x, 0.35), np.zeros_like(x)])


def word_preset() -> np.ndarray:
    """The word preset's path itself: its figure's two titles touched (0.6 px apart)."""
    from puma_env.trajectories import preset

    path = preset("word")
    return path.sample(np.linspace(0.0, path.duration, 2000))[0]


@pytest.mark.parametrize("path", [word_preset, line])
def test_a_flat_path_keeps_a_readable_panel_and_its_title_clear_of_the_figures(drawn, path):
    fig, renderer = drawn([episode(name, path(), 3e-4) for name in ("osc", "osc_observer", "spline_pd")])
    ax_xy = fig.axes[0]
    (x0, x1), (y0, y1) = ax_xy.get_xlim(), ax_xy.get_ylim()
    assert y1 - y0 >= 0.15 * (x1 - x0) - 1e-12, "the line left the panel without height"
    gap = fig._suptitle.get_window_extent(renderer).y0 - ax_xy.title.get_window_extent(renderer).y1
    assert gap > 3, f"the panel's title touches the figure's ({gap:.1f} px apart)"


def test_the_zoom_insets_tick_labels_and_name_are_drawn_clear_of_the_paths(drawn):
    logs = [episode(name, circle()) for name in controller_specs.BASELINES * 2][:10]  # the default run's ten
    centre = np.array([0.6, 0.37, 0.0])
    logs[3].x = centre + 1.15 * (circle() - centre)  # one far off, as the Jacobian transpose's: the limits widen
    fig, renderer = drawn(logs)
    ax_xy = fig.axes[0]
    (inset,) = ax_xy.child_axes
    labels = [label for axis in (inset.xaxis, inset.yaxis) for label in axis.get_ticklabels() if label.get_text()]
    points = np.vstack([ax_xy.transData.transform(line.get_xydata()) for line in ax_xy.lines])  # [px]
    assert labels
    for label in [*labels, zoom_label(inset)]:  # they sit outside the inset's white face, over the outer plot
        box = label.get_window_extent(renderer)
        inside = (
            (points[:, 0] >= box.x0) & (points[:, 0] <= box.x1) & (points[:, 1] >= box.y0) & (points[:, 1] <= box.y1)
        )
        assert not inside.any(), f"the inset's tick label {label.get_text()!r} is drawn over a path"
