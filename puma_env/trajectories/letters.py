"""C5's words: any printable ASCII text in a single-stroke font, as one polyline path.

The glyphs are the Hershey "futural" font (Futura light: simplex strokes, the engravers' and plotters'
classic) from the ``hershey-fonts`` package. A glyph is a few strokes in font units (21 units from
the baseline to the top of the capitals, y down); here they are scaled so that the capitals are
``height`` metres high, with the baseline of the text through ``origin``. The tool cannot lift off
the plane's path, so every move between strokes (within a letter and from one letter to the next)
is a straight segment of the path, drawn too. Descenders (g, j, p, q, y) and some punctuation reach
below the baseline, by at most 7/21 of ``height``; brackets and a few symbols reach 4/21 of it above
the capitals.

Letters keep the font's own widths, unless ``width`` gives every character the same box (the
glyph scaled horizontally to it). ``spacing`` adds a gap after every character.
"""

from __future__ import annotations

import string
from collections.abc import Mapping, Sequence
from functools import cache
from types import MappingProxyType

from puma_env.trajectories.base import as_point, as_positive
from puma_env.trajectories.paths import DEFAULT_MAX_ACCEL, DEFAULT_MAX_SPEED, PolylinePath
from puma_env.validation import check_number

FONT = "futural"
PRINTABLE = "".join(c for c in string.printable if c == " " or not c.isspace())
LETTERS = string.ascii_uppercase
"""The capitals A-Z: what random words are drawn from."""
Point = tuple[float, float]
# A glyph: its strokes (u right, v up, in units of the capital height, from its box's left edge on
# the baseline) and its advance width (same units).
Glyph = tuple[tuple[tuple[Point, ...], ...], float]


@cache
def glyphs(font: str = FONT) -> Mapping[str, Glyph]:
    """The printable ASCII characters (``string.printable`` less whitespace other than space) the
    Hershey font ``font`` draws, normalized to a capital height of 1."""
    from HersheyFonts import HersheyFonts

    hershey = HersheyFonts()
    hershey.load_default_font(font)
    options = hershey.render_options
    top, base = float(options.cap_line), float(options.base_line)
    scale = 1.0 / (base - top)
    table: dict[str, Glyph] = {}
    for char, glyph in hershey.all_glyphs.items():
        if char not in PRINTABLE:
            continue
        strokes = tuple(
            tuple(((x - glyph.left_offset) * scale, (base - y) * scale) for x, y in stroke) for stroke in glyph.strokes
        )
        table[char] = (strokes, glyph.char_width * scale)
    return MappingProxyType(table)


def drawable(font: str = FONT) -> str:
    """The characters ``font`` can write, in ASCII order."""
    return "".join(sorted(glyphs(font)))


def word_points(
    text: str, origin: Sequence[float], height: float, width: float | None = None, spacing: float = 0.0
) -> tuple[Point, ...]:
    """The polyline of ``text`` [m]: strokes in writing order joined by straight moves, the text's
    baseline starting at ``origin``, capitals ``height`` high; ``width``: every character's box [m]
    (default: the font's own widths); ``spacing``: extra gap after each character [m]."""
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"text must be a non-empty string of printable ASCII characters, got {text!r}")
    table = glyphs()
    unknown = sorted(set(text) - set(table))
    if unknown:
        raise ValueError(f"characters {unknown} are not in the font {FONT!r}; it draws: {drawable()!r}")
    x0, y0 = as_point(origin, 2, "origin")
    h = as_positive(height, "height", "m")
    box = None if width is None else as_positive(width, "width", "m")
    gap = check_number("spacing", spacing, 0.0, unit="m")
    points: list[Point] = []
    left = x0
    for char in text:
        strokes, advance = table[char]
        sx = h if box is None or advance == 0.0 else box / advance
        for stroke in strokes:
            for u, v in stroke:
                p = (left + u * sx, y0 + v * h)
                if not points or p != points[-1]:  # a stroke that starts where the last one ended
                    points.append(p)
        left += (advance * h if box is None else box) + gap
    return tuple(points)


def word_path(
    text: str = "PUMA",
    origin: Sequence[float] = (0.38, 0.28),
    height: float = 0.1,
    width: float | None = None,
    spacing: float = 0.0,
    orientation: float = 0.0,
    max_speed: float = DEFAULT_MAX_SPEED,
    max_accel: float = DEFAULT_MAX_ACCEL,
) -> PolylinePath:
    """``text`` written in the Hershey font (``word_points``) as one polyline path, stopping at
    every vertex. The text starts at ``origin`` (x, y) [m] with capitals ``height`` [m] high: a long
    text at the default 0.1 m runs out of the arm's reach (``word_path("Hello, World!")`` does; the
    env refuses such a path, saying where), so write it smaller (``height=0.04``) or shorter;
    ``check_feasible`` tells before."""
    return PolylinePath(word_points(text, origin, height, width, spacing), orientation, max_speed, max_accel)
