"""C5's letters: block capitals as single-stroke polylines, chained into a word.

Each letter is one polyline in a unit box (u right, v up, both in [0, 1]), retracing a stroke where
a pen-up would be needed (the tool cannot lift off the plane's path). Consecutive letters are
joined by a straight move from one letter's last point to the next one's first, which is drawn too.
The default word "PUMA" (letters 0.1 m high, 0.07 m wide, 0.025 m apart, from (0.42, 0.28)) spans
x in [0.42, 0.775] m and y in [0.28, 0.38] m, inside the reach of the upright tool with margin.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import MappingProxyType

from puma_env.trajectories.base import as_point, as_positive
from puma_env.trajectories.paths import DEFAULT_MAX_ACCEL, DEFAULT_MAX_SPEED, PolylinePath

Stroke = tuple[tuple[float, float], ...]

LETTERS: MappingProxyType[str, Stroke] = MappingProxyType(
    {
        "A": ((0, 0), (0.5, 1), (1, 0), (0.75, 0.5), (0.25, 0.5)),
        "E": ((1, 0), (0, 0), (0, 0.5), (0.7, 0.5), (0, 0.5), (0, 1), (1, 1)),
        "F": ((0, 0), (0, 0.5), (0.7, 0.5), (0, 0.5), (0, 1), (1, 1)),
        "H": ((0, 1), (0, 0), (0, 0.5), (1, 0.5), (1, 1), (1, 0)),
        "I": ((0.5, 0), (0.5, 1)),
        "L": ((0, 1), (0, 0), (1, 0)),
        "M": ((0, 0), (0, 1), (0.5, 0.5), (1, 1), (1, 0)),
        "N": ((0, 0), (0, 1), (1, 0), (1, 1)),
        "P": ((0, 0), (0, 1), (1, 1), (1, 0.5), (0, 0.5)),
        "T": ((0.5, 0), (0.5, 1), (0, 1), (1, 1)),
        "U": ((0, 1), (0, 0), (1, 0), (1, 1)),
        "V": ((0, 1), (0.5, 0), (1, 1)),
        "W": ((0, 1), (0.25, 0), (0.5, 0.6), (0.75, 0), (1, 1)),
        "Z": ((0, 1), (1, 1), (0, 0), (1, 0)),
    }
)


def word_points(
    text: str, origin: Sequence[float], height: float, width: float, spacing: float
) -> tuple[tuple[float, float], ...]:
    """The polyline of ``text`` [m]: letter k's box has its lower left corner at
    origin + (k (width + spacing), 0); a space leaves a box empty."""
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"text must be a non-empty string of letters, got {text!r}")
    unknown = sorted({c for c in text.upper() if c != " " and c not in LETTERS})
    if unknown:
        raise ValueError(f"letters {unknown} have no stroke; available: {''.join(sorted(LETTERS))} and space")
    x0, y0 = as_point(origin, 2, "origin")
    h = as_positive(height, "height", "m")
    w = as_positive(width, "width", "m")
    gap = as_positive(spacing, "spacing", "m")
    points: list[tuple[float, float]] = []
    for k, char in enumerate(text.upper()):
        if char == " ":
            continue
        left = x0 + k * (w + gap)
        points.extend((left + u * w, y0 + v * h) for u, v in LETTERS[char])
    return tuple(points)


def word_path(
    text: str = "PUMA",
    origin: Sequence[float] = (0.42, 0.28),
    height: float = 0.1,
    width: float = 0.07,
    spacing: float = 0.025,
    orientation: float = 0.0,
    max_speed: float = DEFAULT_MAX_SPEED,
    max_accel: float = DEFAULT_MAX_ACCEL,
) -> PolylinePath:
    """``text`` written in block capitals (``LETTERS``) as one polyline path."""
    return PolylinePath(word_points(text, origin, height, width, spacing), orientation, max_speed, max_accel)
