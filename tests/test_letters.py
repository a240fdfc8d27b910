"""word_path: any printable ASCII text in the Hershey stroke font, scaled to a height and origin."""

from __future__ import annotations

import re
import string
from pathlib import Path

import numpy as np
import pytest
from HersheyFonts import HersheyFonts

from puma_env.trajectories import check_feasible, preset
from puma_env.trajectories.letters import FONT, PRINTABLE, drawable, word_path, word_points

PRESETS_PAGE = Path(__file__).resolve().parents[1] / "docs" / "environment.md"  # the presets' table


def font_points(text: str, origin: tuple[float, float], height: float) -> list[tuple[float, float]]:
    """The expected points, straight from the hershey-fonts package: its own text iterator with the
    scale and offset that put the baseline on ``origin`` and the capitals ``height`` high."""
    font = HersheyFonts()
    font.load_default_font(FONT)
    top, base = font.render_options.cap_line, font.render_options.base_line
    s = height / (base - top)
    font.render_options.update(xofs=origin[0], yofs=origin[1] + base * s, scalex=s, scaley=-s, spacing=0)
    points: list[tuple[float, float]] = []
    for stroke in font.strokes_for_text(text):
        for p in stroke:
            if not points or not np.allclose(p, points[-1], rtol=0, atol=1e-15):
                points.append(p)
    return points


def test_the_font_draws_every_printable_ascii_character():
    assert drawable() == "".join(sorted(PRINTABLE)) and len(PRINTABLE) == 95
    assert set(string.ascii_letters + string.digits + string.punctuation + " ") == set(drawable())
    for char in drawable().strip():
        assert len(word_points(f"{char}", (0.5, 0.3), 0.05)) >= 2, char


@pytest.mark.parametrize("text", ["PUMA", "Hello, World!", "x = 4.2 (m/s)", "{j_q@3}"])
def test_points_are_the_fonts_strokes_scaled_to_height_and_origin(text):
    expected = np.array(font_points(text, (0.41, 0.27), 0.06))
    np.testing.assert_allclose(word_points(text, (0.41, 0.27), 0.06), expected, rtol=0, atol=1e-12)


def test_capitals_stand_on_the_baseline_and_are_height_high():
    points = np.array(word_points("HEIL", (0.4, 0.3), 0.05))
    assert points[:, 1].min() == pytest.approx(0.3) and points[:, 1].max() == pytest.approx(0.35)
    descender = np.array(word_points("g", (0.4, 0.3), 0.05))
    assert descender[:, 1].min() < 0.3 - 0.01  # below the baseline
    every = np.array(word_points(drawable().strip(), (0.0, 0.0), 21.0))  # in font units
    assert every[:, 1].min() == pytest.approx(-7.0) and every[:, 1].max() == pytest.approx(25.0)  # the docstring


def test_width_gives_every_character_the_same_box_and_spacing_a_gap():
    w, gap = 0.04, 0.01
    points = np.array(word_points("II", (0.4, 0.3), 0.05, w, gap))
    stems = np.unique(points[:, 0].round(12))
    assert len(stems) == 2 and stems[1] - stems[0] == pytest.approx(w + gap)
    assert stems[0] == pytest.approx(0.4 + w / 2)  # 'I' is a stem at the middle of its box


def test_unknown_characters_raise_with_what_the_font_draws():
    message = f"characters ['\\t', 'é'] are not in the font 'futural'; it draws: {drawable()!r}"
    with pytest.raises(ValueError, match=re.escape(message)):
        word_path("Caf\té")
    for bad, match in [("", "non-empty"), ("   ", "non-empty"), (3, "non-empty")]:
        with pytest.raises(ValueError, match=match):
            word_path(bad)
    with pytest.raises(ValueError, match="spacing must be a finite number >= 0"):
        word_path("A", spacing=float("nan"))


def test_the_word_preset_is_feasible_and_the_presets_table_states_its_duration():
    path = preset("word")
    report = check_feasible(path)
    assert report.ok, report.problems
    (row,) = [line for line in PRESETS_PAGE.read_text(encoding="utf-8").splitlines() if line.startswith("| `word` |")]
    assert '"PUMA" in the Hershey stroke font' in row and row.endswith(f"| {path.duration:.1f} s |")
    assert word_path("Hello, World!").duration > path.duration
