"""Named trajectories of the lab, and trajectories built from config mappings / YAML files.

Task-space presets (``PRESET_NAMES``, what the env tracks):

| preset | what it is |
|---|---|
| `circle` | C1: the lab's circle, one turn in 5 s (desired velocity jumps at t = 0) |
| `blended_circles` | C4: three turns with parabolic blends, 20 s (the env's default task) |
| `line` | C5: the circle's horizontal diameter, from (0.8, 0.35) to (0.4, 0.35) and back |
| `square` | C5: the axis-aligned square inscribed in the lab's circle |
| `word` | C5: "PUMA" in a single-stroke (Hershey) font, capitals 0.1 m high |

Joint-space presets (``JOINT_PRESET_NAMES``): ``via_points`` (B1) and ``approach`` (B2c).

A config mapping is either ``{"preset": name}`` or ``{"type": t, ...}`` with the keyword arguments
of the builder of type t (``CONFIG_TYPES``); ``configs/trajectories/*.yaml`` hold the presets in
that form.
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType

from puma_env.trajectories.base import Trajectory, check_duration
from puma_env.trajectories.feasibility import check_feasible
from puma_env.trajectories.joint import (
    approach_move,
    lab_via_point_spline,
    min_duration_spline,
    via_point_spline,
)
from puma_env.trajectories.letters import word_path
from puma_env.trajectories.paths import PolylinePath, line, polygon
from puma_env.trajectories.task import BlendedCircle, Circle, blended_circle
from puma_env.yaml_files import read_yaml_file

_TASK_PRESETS: Mapping[str, Callable[[], Trajectory]] = MappingProxyType(
    {
        "circle": Circle,
        "blended_circles": BlendedCircle,
        "line": line,
        "square": polygon,
        "word": word_path,
    }
)
_JOINT_PRESETS: Mapping[str, Callable[[], Trajectory]] = MappingProxyType(
    {"via_points": lab_via_point_spline, "approach": approach_move}
)
PRESET_NAMES: tuple[str, ...] = tuple(_TASK_PRESETS)
"""The task-space presets' names (the module doc's table): the paths the env's ``trajectory`` takes by name."""
JOINT_PRESET_NAMES: tuple[str, ...] = tuple(_JOINT_PRESETS)
"""The joint-space presets' names: ``via_points`` (B1) and ``approach`` (B2c)."""

CONFIG_TYPES: Mapping[str, Callable[..., Trajectory]] = MappingProxyType(
    {
        "circle": Circle,
        "blended_circle": blended_circle,
        "polyline": PolylinePath,
        "line": line,
        "polygon": polygon,
        "word": word_path,
        "via_points": via_point_spline,
        "min_duration": min_duration_spline,
    }
)
"""A config's ``type`` -> the builder its other keys are the keyword arguments of."""


def preset(name: str) -> Trajectory:
    """A new trajectory for a preset name (``PRESET_NAMES`` or ``JOINT_PRESET_NAMES``)."""
    builder = _TASK_PRESETS.get(name) or _JOINT_PRESETS.get(name)
    if builder is None:
        raise ValueError(
            f"unknown trajectory preset {name!r}; valid names: {', '.join(PRESET_NAMES + JOINT_PRESET_NAMES)}"
        )
    return builder()


def _parameters(builder: Callable[..., Trajectory]) -> tuple[list[str], list[str]]:
    """(all keyword names, required names) of a builder."""
    params = inspect.signature(builder).parameters.values()
    return [p.name for p in params], [p.name for p in params if p.default is inspect.Parameter.empty]


def trajectory_from_config(config: Mapping[str, object], check: bool = True) -> Trajectory:
    """Build a trajectory from ``{"preset": name}`` or ``{"type": ..., <arguments>}``.

    With ``check`` (default) a built trajectory must pass ``check_feasible`` on the nominal model,
    else ``ValueError`` says when and by how much it fails (presets are known to pass).
    """
    if not isinstance(config, Mapping):
        raise ValueError(f"a trajectory config must be a mapping, got {type(config).__name__}: {config!r}")
    keys = set(config)
    if "preset" in keys:
        if keys != {"preset"}:
            extra = sorted(keys - {"preset"})
            raise ValueError(f"a preset config takes only the key 'preset', got extra keys {extra}")
        name = config["preset"]
        if not isinstance(name, str):
            raise ValueError(f"preset must be a name, got {name!r}")
        return preset(name)
    if "type" not in keys:
        raise ValueError(
            f"a trajectory config needs 'preset' or 'type', got keys {sorted(keys)}; "
            f"valid types: {', '.join(CONFIG_TYPES)}"
        )
    kind = config["type"]
    builder = CONFIG_TYPES.get(kind) if isinstance(kind, str) else None
    if builder is None:
        # A preset's name as a type (blended_circles is the type blended_circle with the lab's numbers).
        hint = f" ({kind!r} is a preset: {{preset: {kind}}})" if kind in PRESET_NAMES + JOINT_PRESET_NAMES else ""
        raise ValueError(f"unknown trajectory type {kind!r}{hint}; valid types: {', '.join(CONFIG_TYPES)}")
    names, required = _parameters(builder)
    arguments = {k: v for k, v in config.items() if k != "type"}
    unknown = sorted(set(arguments) - set(names))
    if unknown:
        raise ValueError(f"unknown keys {unknown} for trajectory type {kind!r}; valid keys: type, {', '.join(names)}")
    missing = [k for k in required if k not in arguments]
    if missing:
        raise ValueError(f"trajectory type {kind!r} needs the keys {missing}")
    try:
        trajectory = builder(**arguments)
        check_duration(trajectory, strict=False)  # before anything samples it over its duration
    except (TypeError, ValueError) as err:
        raise ValueError(f"trajectory type {kind!r}: {err}") from err
    if check:
        check_feasible(trajectory).raise_if_infeasible()
    return trajectory


def load_trajectory(path: str | Path, check: bool = True) -> Trajectory:
    """``trajectory_from_config`` of a YAML file; ``ValueError`` naming the file (and the line and
    column of a YAML error) when it cannot be read, is not YAML or not a valid config."""
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"a trajectory file is a YAML file path, got {path!r}")
    path = Path(path)
    config = read_yaml_file(path)
    if not isinstance(config, Mapping):
        raise ValueError(f"{path}: a trajectory config must be a YAML mapping, got {type(config).__name__}")
    try:
        return trajectory_from_config(config, check=check)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from err
