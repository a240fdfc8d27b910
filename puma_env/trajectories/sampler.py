"""Random feasible task-space paths: the task distribution of ``PumaTrack-v0(trajectory="random")``.

``sample_path(rng, model)`` draws one path from a ``numpy.random.Generator`` and returns it with the
config mapping it was built from (``trajectory_from_config`` builds the same path again, so a drawn
path can be written to YAML). A draw picks a kind by ``PathDistribution.weights``, then (all
uniform, in the ranges of the ``PathDistribution``):

- `circle`: C1 form: centre, radius, start angle, direction, tip speed, tool angle alpha_d and a
  duration; the turns follow (turns = duration * speed / (2 pi radius)). Like the lab's C1 it starts
  at full speed (a velocity jump at t = 0).
- `blended_circle`: C4 form: as the circle, plus a blend time (the rate's ramp at each end, at most
  half the duration); turns and rate acceleration follow from the duration.
- `polyline`: 3 to 6 points in the region (consecutive points at least ``min_segment`` apart), rest
  to rest at each point (``PolylinePath``).
- `word`: 1 to 4 random capitals (``LETTERS``, the Hershey font's), letter height drawn, width
  0.5-0.8 of it, placed at random with its letters' boxes inside the region (Q's tail reaches 2/21
  of the letter height below its box, so a word with a Q can dip that far below the region).

Polylines and words are timed to the drawn duration: the quintic segments at the speed and
acceleration limits (``max_speed``, ``max_accel``) give the shortest duration; a longer drawn
duration slows every segment by the same factor k (speed / k, acceleration / k^2), and a path whose
shortest duration exceeds the drawn one is redrawn. Every path has a duration in ``duration``.

Every returned path passes ``check_feasible`` on the given plant model (reach, singularity, joint
ranges, torques by inverse dynamics). An infeasible draw is redrawn, kind included, at most
``max_tries`` times in all, then ``ValueError`` reports the last problems. The weights and ranges
are those of the draw before that: words are redrawn most (most of them for not fitting the
region or their duration), so they come out less often than their weight; circles and blended
circles, redrawn least, come out a little more often than theirs, polylines about as often. The
path depends on the generator's state alone: the same state gives the same path (and advances the
generator the same way).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, Literal

import mujoco
import numpy as np

from puma_env.model import PAYLOAD_BODY, load_model, torque_limits
from puma_env.trajectories.base import MAX_DURATION, Trajectory
from puma_env.trajectories.feasibility import check_feasible
from puma_env.trajectories.letters import LETTERS, word_points
from puma_env.trajectories.paths import segment_duration
from puma_env.trajectories.presets import trajectory_from_config
from puma_env.validation import check_number, check_whole

PathKind = Literal["circle", "blended_circle", "polyline", "word"]
PATH_KINDS: tuple[PathKind, ...] = ("circle", "blended_circle", "polyline", "word")
Range = tuple[float, float]

_LETTER_CHOICES = "".join(sorted(LETTERS))
_POINT_DRAWS = 1000  # draws per polyline point before a region too tight for min_segment gives up


def _check_range(name: str, value: object, positive: bool = False, maximum: float | None = None) -> Range:
    try:
        lo, hi = (float(v) for v in value)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (low, high), got {value!r}") from None
    finite = math.isfinite(lo) and math.isfinite(hi) and lo <= hi
    if not finite or (positive and lo <= 0.0) or (maximum is not None and hi > maximum):
        bound = ("0 < low <= high" if positive else "low <= high") + ("" if maximum is None else f" <= {maximum:g}")
        raise ValueError(f"{name} must be a pair of finite numbers with {bound}, got {value!r}")
    return lo, hi


@dataclass(frozen=True)
class PathDistribution:
    """The ranges paths are drawn from (uniform in each); the defaults keep paths inside the
    lab's workspace around its circle, at speeds up to the C1 circle's 0.25 m/s. A range is a pair
    (low, high).

    Attributes:
        weights: relative frequencies of the kinds, in the order of ``PATH_KINDS``: circle,
            blended_circle, polyline, word (>= 0, not all 0).
        duration: a path's duration [s], at most ``MAX_DURATION`` (3600 s), the longest the env takes.
        orientation: the tool angle alpha_d [rad], fixed along a path.
        center_x: x of a circle's centre [m].
        center_y: y of a circle's centre [m].
        radius: a circle's radius [m].
        speed: a circle's tip speed [m/s] (at cruise for a blended one).
        blend_time: a blended circle's blend time [s], capped at half the duration.
        region_x: x range where polyline points and words lie [m].
        region_y: y range of that region [m].
        points: the number of a polyline's points, both bounds included.
        min_segment: the least distance between consecutive polyline points [m].
        letters: a word's number of letters, both bounds included.
        letter_height: a word's capital height [m].
        max_speed: peak tip speed of polylines and words [m/s].
        max_accel: peak tip acceleration of polylines and words [m/s^2].
        max_tries: draws before ``sample_path`` gives up with ``ValueError``.
    """

    weights: tuple[float, float, float, float] = (0.15, 0.35, 0.3, 0.2)
    duration: Range = (5.0, 20.0)
    orientation: Range = (-0.5, 0.5)
    center_x: Range = (0.45, 0.7)
    center_y: Range = (0.2, 0.5)
    radius: Range = (0.05, 0.2)
    speed: Range = (0.05, 0.25)
    blend_time: Range = (1.0, 5.0)
    region_x: Range = (0.35, 0.8)
    region_y: Range = (0.1, 0.6)
    points: tuple[int, int] = (3, 6)
    min_segment: float = 0.05
    letters: tuple[int, int] = (1, 4)
    letter_height: Range = (0.05, 0.12)
    max_speed: float = 0.25
    max_accel: float = 0.6
    max_tries: int = 100

    def __post_init__(self) -> None:
        try:
            weights = tuple(float(w) for w in self.weights) if not isinstance(self.weights, str) else ()
        except (TypeError, ValueError):
            weights = ()
        valid = all(math.isfinite(w) and w >= 0 for w in weights) and any(weights)
        if len(weights) != len(PATH_KINDS) or not valid:
            raise ValueError(
                f"weights must be {len(PATH_KINDS)} numbers >= 0, not all 0 (for {PATH_KINDS}), got {self.weights!r}"
            )
        object.__setattr__(self, "weights", weights)
        # A path of at most MAX_DURATION [s], as the env takes (a day-long draw ground its reset for minutes).
        object.__setattr__(self, "duration", _check_range("duration", self.duration, True, MAX_DURATION))
        for name in ("radius", "speed", "blend_time", "letter_height"):
            object.__setattr__(self, name, _check_range(name, getattr(self, name), positive=True))
        for name in ("orientation", "center_x", "center_y", "region_x", "region_y"):
            object.__setattr__(self, name, _check_range(name, getattr(self, name)))
        for name, low in (("points", 2), ("letters", 1)):
            pair = getattr(self, name)
            lo, hi = pair if isinstance(pair, tuple | list) and len(pair) == 2 else (None, None)
            if not (isinstance(lo, int) and isinstance(hi, int) and low <= lo <= hi):
                raise ValueError(f"{name} must be a pair of integers {low} <= low <= high, got {getattr(self, name)!r}")
        for name in ("min_segment", "max_speed", "max_accel"):
            check_number(name, getattr(self, name), 0.0, strict=True)
        check_whole("max_tries", self.max_tries)
        diagonal = math.dist(*zip(self.region_x, self.region_y, strict=True))
        if self.weights[PATH_KINDS.index("polyline")] > 0 and self.min_segment >= diagonal:
            raise ValueError(
                f"min_segment must be below the diagonal of region_x x region_y ({diagonal:.3f} m) for polylines "
                f"to be drawn, got {self.min_segment!r}"
            )

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> PathDistribution:
        if not isinstance(mapping, Mapping):
            raise ValueError(f"a path distribution is a mapping of its fields, got {mapping!r}")
        valid = [f.name for f in fields(cls)]
        unknown = sorted(set(mapping) - set(valid))
        if unknown:
            raise ValueError(f"unknown path distribution key(s) {unknown}; valid: {valid}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in mapping.items()})


def _uniform(rng: np.random.Generator, bounds: Range) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _circle_geometry(rng: np.random.Generator, dist: PathDistribution) -> dict[str, Any]:
    return {
        "center": [_uniform(rng, dist.center_x), _uniform(rng, dist.center_y)],
        "radius": _uniform(rng, dist.radius),
        "start_angle": _uniform(rng, (-math.pi, math.pi)),
        "orientation": _uniform(rng, dist.orientation),
    }


def _draw_circle(rng: np.random.Generator, dist: PathDistribution, duration: float) -> dict[str, Any]:
    geometry = _circle_geometry(rng, dist)
    direction = 1.0 if rng.random() < 0.5 else -1.0
    rate = _uniform(rng, dist.speed) / geometry["radius"]
    turns = duration * rate / (2.0 * math.pi)
    return {"type": "circle", **geometry, "angular_velocity": direction * rate, "turns": turns}


def _draw_blended_circle(rng: np.random.Generator, dist: PathDistribution, duration: float) -> dict[str, Any]:
    geometry = _circle_geometry(rng, dist)
    direction = 1 if rng.random() < 0.5 else -1
    rate = _uniform(rng, dist.speed) / geometry["radius"]
    blend = min(_uniform(rng, dist.blend_time), 0.5 * duration)
    # Trapezoidal profile: duration = 2 pi turns / rate + blend, with rate / blend the acceleration.
    turns = (duration - blend) * rate / (2.0 * math.pi)
    return {"type": "blended_circle", **geometry, "direction": direction, "turns": turns,
            "max_rate": rate, "max_accel": rate / blend}  # fmt: skip


def _timed(points: list[list[float]], dist: PathDistribution, duration: float) -> tuple[float, float] | None:
    """(max_speed, max_accel) that make the quintic polyline through ``points`` last ``duration``,
    or None when it takes longer even at the limits."""
    shortest = sum(
        segment_duration(math.dist(a, b), dist.max_speed, dist.max_accel) for a, b in itertools.pairwise(points)
    )
    if shortest > duration:
        return None
    k = duration / shortest
    return dist.max_speed / k, dist.max_accel / (k * k)


def _draw_polyline(rng: np.random.Generator, dist: PathDistribution, duration: float) -> dict[str, Any] | None:
    n = int(rng.integers(dist.points[0], dist.points[1] + 1))
    points: list[list[float]] = []
    for _ in range(_POINT_DRAWS * n):  # in a region much larger than min_segment, a few draws
        p = [_uniform(rng, dist.region_x), _uniform(rng, dist.region_y)]
        if not points or math.dist(points[-1], p) >= dist.min_segment:
            points.append(p)
            if len(points) == n:
                break
    else:  # a region hardly larger than min_segment: give up this draw
        return None
    orientation = _uniform(rng, dist.orientation)
    limits = _timed(points, dist, duration)
    if limits is None:
        return None
    return {"type": "polyline", "points": points, "orientation": orientation,
            "max_speed": limits[0], "max_accel": limits[1]}  # fmt: skip


def _draw_word(rng: np.random.Generator, dist: PathDistribution, duration: float) -> dict[str, Any] | None:
    n = int(rng.integers(dist.letters[0], dist.letters[1] + 1))
    text = "".join(str(rng.choice(list(_LETTER_CHOICES))) for _ in range(n))
    height = _uniform(rng, dist.letter_height)
    width = height * _uniform(rng, (0.5, 0.8))
    spacing = 0.25 * height
    span_x = n * width + (n - 1) * spacing
    orientation = _uniform(rng, dist.orientation)
    (x_lo, x_hi), (y_lo, y_hi) = dist.region_x, dist.region_y
    if span_x > x_hi - x_lo or height > y_hi - y_lo:
        return None
    origin = [_uniform(rng, (x_lo, x_hi - span_x)), _uniform(rng, (y_lo, y_hi - height))]
    points = [list(p) for p in word_points(text, origin, height, width, spacing)]
    limits = _timed(points, dist, duration)
    if limits is None:
        return None
    return {"type": "word", "text": text, "origin": origin, "height": height, "width": width,
            "spacing": spacing, "orientation": orientation, "max_speed": limits[0], "max_accel": limits[1]}  # fmt: skip


_DRAW = {"circle": _draw_circle, "blended_circle": _draw_blended_circle, "polyline": _draw_polyline,
         "word": _draw_word}  # fmt: skip


def draw_path_config(rng: np.random.Generator, dist: PathDistribution | None = None) -> dict[str, Any] | None:
    """One draw of a path config (``trajectory_from_config`` form), not yet checked on a plant;
    None when a polyline or word does not fit the region or cannot be timed to its drawn duration
    (the caller redraws)."""
    dist = PathDistribution() if dist is None else dist
    weights = np.asarray(dist.weights)
    kind = PATH_KINDS[int(rng.choice(len(PATH_KINDS), p=weights / weights.sum()))]
    duration = _uniform(rng, dist.duration)
    return _DRAW[kind](rng, dist, duration)


def sample_path(
    rng: np.random.Generator, model: mujoco.MjModel | None = None, dist: PathDistribution | None = None
) -> tuple[Trajectory, dict[str, Any]]:
    """A feasible path on ``model`` (default: the nominal plant) and its config; redraws an
    infeasible or untimeable draw, at most ``dist.max_tries`` draws, then ``ValueError``."""
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    dist = PathDistribution() if dist is None else dist
    last = "no draw fit the region (a polyline's points min_segment apart, a word's span) and its duration range"
    lo, hi = dist.duration
    starts: list[tuple[float, ...]] = []  # the start pose of each draw the check refused
    for _ in range(dist.max_tries):
        config = draw_path_config(rng, dist)
        if config is None:
            continue
        trajectory = trajectory_from_config(config, check=False)
        if not lo - 1e-9 <= trajectory.duration <= hi + 1e-9:  # guards the timing arithmetic
            last = f"{config['type']} lasts {trajectory.duration:.3f} s, outside [{lo}, {hi}] s"
            continue
        report = check_feasible(trajectory, model)
        if report.ok:
            return trajectory, config
        last = f"{config['type']}: " + "; ".join(report.problems)
        starts.append(tuple(np.asarray(trajectory.sample(0.0)[0], dtype=float).tolist()))
    raise ValueError(
        f"no feasible path in {dist.max_tries} draws (max_tries) from this distribution; the last: {last}. "
        + (_unheld(starts, model) or "Narrow the ranges (region, centre, radius, speed) or raise max_tries")
    )


@dataclass(frozen=True)
class _Rest:
    """The arm at rest at one pose for an instant: how an episode starts on its path's first point."""

    pose: tuple[float, ...]
    space: Literal["task"] = "task"
    duration: float = 0.0

    def sample(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p = np.broadcast_to(np.asarray(self.pose), (*np.shape(t), 3)).copy()
        return p, np.zeros_like(p), np.zeros_like(p)


def _unheld(starts: list[tuple[float, ...]], model: mujoco.MjModel | None) -> str:
    """When the plant cannot even hold the arm still (inverse dynamics at rest, over the torque
    limits) at the start of most refused draws, a message naming the plant as the cause: no speed
    or size of a path helps there, and every episode starts at rest on its path's first point."""
    model = load_model() if model is None else model  # once, not in each check
    rests = [check_feasible(_Rest(pose), model) for pose in starts]
    over = [report for report in rests if report.max_torque_ratio.value > 1.0]  # NaN (out of reach): not over
    if len(over) <= len(starts) / 2:
        return ""
    worst = over[-1].max_abs_torque
    j = int(worst.joint)  # type: ignore[arg-type]  (a torque over its limit has its joint)
    payload = float(model.body(PAYLOAD_BODY).mass[0])
    return (
        f"The plant{f' (payload {payload:g} kg)' if payload > 0 else ''} cannot do the sampled paths: holding the "
        f"arm still at the start already needs more than the torque limits in {len(over)} of the {len(starts)} "
        f"draws checked (the last: joint {j + 1}, {worst.value:.1f} Nm at rest, over its limit of "
        f"{torque_limits(model)[j]:.1f} Nm). Lighten the plant, or draw the paths where it can hold the arm "
        "(region, centre)"
    )


class PathSampler:
    """``sampler(rng)`` -> a feasible path on ``model``: what the env calls at every reset."""

    def __init__(self, model: mujoco.MjModel | None = None, dist: PathDistribution | None = None) -> None:
        self.model = model
        self.dist = PathDistribution() if dist is None else dist
        self.last_config: dict[str, Any] | None = None

    def __call__(self, rng: np.random.Generator) -> Trajectory:
        """A feasible path drawn with ``rng`` from ``dist``; its config is kept in ``last_config``."""
        trajectory, self.last_config = sample_path(rng, self.model, self.dist)
        return trajectory


__all__ = ["PATH_KINDS", "PathDistribution", "PathKind", "PathSampler", "draw_path_config",
           "sample_path"]  # fmt: skip
