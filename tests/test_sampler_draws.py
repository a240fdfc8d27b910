"""What the random path sampler draws stays inside its ``PathDistribution``: circles in their
ranges, words inside the region, blend times at most half the duration, and polylines and words
timed to last their drawn duration."""

from __future__ import annotations

import math

import numpy as np

from puma_env.trajectories import trajectory_from_config
from puma_env.trajectories.letters import word_points
from puma_env.trajectories.sampler import PATH_KINDS, PathDistribution, draw_path_config

DRAWS = 40
SLACK = 1e-12  # speed = (speed / radius) * radius is exact only to the last bits


def drawn(kinds: set[str], **ranges) -> tuple[PathDistribution, list[dict]]:
    """The distribution of only ``kinds`` (default ranges unless given) and its configs of
    ``DRAWS`` draws from ``default_rng(0)`` (a draw that does not fit is left out)."""
    dist = PathDistribution(weights=tuple(1.0 if k in kinds else 0.0 for k in PATH_KINDS), **ranges)
    rng = np.random.default_rng(0)
    configs = [draw_path_config(rng, dist) for _ in range(DRAWS)]
    return dist, [c for c in configs if c is not None]


def within(value: float, bounds: tuple[float, float]) -> bool:
    return bounds[0] - SLACK <= value <= bounds[1] + SLACK


def test_circles_and_blended_circles_lie_in_the_ranges_of_the_distribution():
    dist, configs = drawn({"circle", "blended_circle"})
    assert {c["type"] for c in configs} == {"circle", "blended_circle"}
    for c in configs:
        radius = c["radius"]
        rate = abs(c["angular_velocity"]) if c["type"] == "circle" else c["max_rate"]
        assert within(radius, dist.radius), c
        assert within(rate * radius, dist.speed), c  # the tip speed
        assert within(c["center"][0], dist.center_x) and within(c["center"][1], dist.center_y), c
        assert within(c["orientation"], dist.orientation), c


def test_every_letter_box_of_a_drawn_word_lies_inside_the_region():
    dist, configs = drawn({"word"})
    assert len(configs) >= DRAWS // 2
    (x_lo, x_hi), (y_lo, y_hi) = dist.region_x, dist.region_y
    for c in configs:
        n, (x0, y0) = len(c["text"]), c["origin"]
        assert x_lo <= x0 and x0 + n * c["width"] + (n - 1) * c["spacing"] <= x_hi + SLACK, c
        assert y_lo <= y0 and y0 + c["height"] <= y_hi + SLACK, c
        xs = [p[0] for p in word_points(c["text"], c["origin"], c["height"], c["width"], c["spacing"])]
        assert x_lo - SLACK <= min(xs) and max(xs) <= x_hi + SLACK, c


def test_a_blended_circles_blend_time_is_at_most_half_its_duration():
    _, configs = drawn({"blended_circle"})
    capped = 0
    for c in configs:
        duration = trajectory_from_config(c, check=False).duration
        blend = c["max_rate"] / c["max_accel"]
        assert blend <= 0.5 * duration * (1 + 1e-9), (blend, duration)
        capped += math.isclose(blend, 0.5 * duration)
    assert capped > 0  # the draws reach the cap, so it is what bounds them


def test_polylines_and_words_last_exactly_their_drawn_duration():
    _, configs = drawn({"polyline", "word"}, duration=(15.0, 15.0))
    assert {c["type"] for c in configs} == {"polyline", "word"}
    for c in configs:
        assert math.isclose(trajectory_from_config(c, check=False).duration, 15.0, rel_tol=1e-9), c
