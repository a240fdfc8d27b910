"""``puma-eval --trajectory`` and the plant options: scenarios made from the command line.

``--trajectory`` takes a trajectory config file (the ``configs/trajectories/*.yaml`` format: a
mapping with ``type`` and the builder's arguments, or ``preset``; a ``configs/...`` path missing
from the current folder is the shipped one) or a task-space preset name; the row is named after
the argument as given. ``--payload``, ``--friction-scale`` and
``--torque-noise`` set the plant of every scenario of the run (its name then says so). Every such
scenario is made once before anything runs (``probe``): the env checks the path on its plant with
``check_feasible`` and refuses an infeasible one with that check's message.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym

import puma_env
from puma_env.resources import configs_dir
from puma_env.trajectories import PRESET_NAMES, trajectory_from_config
from puma_env.validation import number_rule
from puma_env.yaml_files import YAMLFileError, read_yaml_file
from train.evaluation.scenarios import Scenario
from train.evaluation.specs import UsageError


@dataclass(frozen=True)
class PlantOptions:
    """Plant settings from the command line; ``None`` keeps the scenario's own."""

    payload: float | None = None  # kg at the tool tip
    friction_scale: float | None = None  # x the nominal viscous and Coulomb friction
    torque_noise: float | None = None  # std of the torque noise, fraction of each joint's limit

    def __post_init__(self) -> None:
        for flag, value in self._flags():
            if value is not None and not (math.isfinite(value) and value >= 0.0):
                raise UsageError(f"{flag} must be {number_rule(0.0)}, got {value}")

    def _flags(self) -> tuple[tuple[str, float | None], ...]:
        return (
            ("--payload", self.payload),
            ("--friction-scale", self.friction_scale),
            ("--torque-noise", self.torque_noise),
        )

    @property
    def any(self) -> bool:
        return any(value is not None for _, value in self._flags())

    def env_kwargs(self) -> dict[str, float]:
        keys = ("payload", "friction_scale", "torque_noise_scale")
        return {k: v for k, (_, v) in zip(keys, self._flags(), strict=True) if v is not None}

    def label(self) -> str:
        """E.g. 'payload 2 kg, friction x1.5' (empty without options)."""
        parts = []
        if self.payload is not None:
            parts.append(f"payload {self.payload:g} kg")
        if self.friction_scale is not None:
            parts.append(f"friction x{self.friction_scale:g}")
        if self.torque_noise is not None:
            parts.append(f"torque noise {self.torque_noise:.3g}")
        return ", ".join(parts)


def _read_config(path: Path) -> dict[str, Any]:
    try:
        config = read_yaml_file(path)
    except YAMLFileError as error:
        raise UsageError(f"--trajectory {error}") from None
    if config is None:
        raise UsageError(f"--trajectory {path}: the file is empty; expected a trajectory config mapping")
    if not isinstance(config, dict):
        raise UsageError(f"--trajectory {path}: expected a trajectory config mapping, got {config!r}")
    return config


def trajectory_scenario(value: str) -> Scenario:
    """The scenario of one ``--trajectory`` value: a config file or a task-space preset name."""
    path = Path(value).expanduser()
    if not path.exists() and not path.is_absolute() and path.parts[:1] == ("configs",):
        shipped = configs_dir().joinpath(*path.parts[1:])  # the repository's configs/, from any folder
        path = shipped if shipped.is_file() else path
    if path.is_file() or path.suffix.lower() in (".yaml", ".yml"):
        config = _read_config(path)
        try:  # the builder's checks and check_feasible on the nominal model
            trajectory_from_config(config)
        except ValueError as error:
            raise UsageError(f"--trajectory {value}: {' '.join(str(error).split())}") from None
        return Scenario(value, f"the trajectory of {value}", {"trajectory": config})
    if value in PRESET_NAMES:
        return Scenario(value, f"the trajectory preset {value!r}", {"trajectory": value})
    raise UsageError(
        f"--trajectory {value}: neither a trajectory config file (.yaml) nor a preset ({', '.join(PRESET_NAMES)})"
    )


def with_plant(scenario: Scenario, plant: PlantOptions) -> Scenario:
    """``scenario`` on the plant of ``plant`` (unchanged without options)."""
    if not plant.any:
        return scenario
    label = plant.label()
    return Scenario(
        f"{scenario.name} [{label}]",
        f"{scenario.description}; {label}",
        {**scenario.env_kwargs, **plant.env_kwargs()},
        path_set=scenario.path_set,
        robot_models=scenario.robot_models,
        base_name=scenario.base_name,
    )


def probe(scenarios: Sequence[Scenario]) -> None:
    """Make (and close) the env of every scenario, and of every path of a path set: the env's own
    checks (plant values, ``check_feasible`` on its plant) refuse a bad one before anything runs."""
    for scenario in scenarios:
        for one in scenario.path_scenarios() or (scenario,):
            try:
                gym.make(puma_env.ENV_ID, **one.make_kwargs()).close()
            except ValueError as error:
                raise UsageError(f"scenario {scenario.name!r}: {' '.join(str(error).split())}") from None


def compose(named: Sequence[Scenario], trajectories: Sequence[str], plant: PlantOptions) -> list[Scenario]:
    """The run's scenarios: ``named`` then one per ``--trajectory``, each on ``plant``; an env is
    made for each custom one (and for all when plant options are given) to refuse bad ones now."""
    custom = [trajectory_scenario(v) for v in dict.fromkeys(trajectories)]
    scenarios = [with_plant(s, plant) for s in [*named, *custom]]
    names = [s.name for s in scenarios]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise UsageError(f"scenario(s) {', '.join(twice)} given twice (as a name and as --trajectory)")
    probe(scenarios if plant.any else scenarios[len(named) :])
    return scenarios
