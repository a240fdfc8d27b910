"""Controllers by name, from the YAML files of ``configs/controllers`` (shipped with the package)."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal, get_args

from controllers.computed_torque import ComputedTorqueController
from controllers.config import (
    ComputedTorqueConfig,
    JTConfig,
    MPCConfig,
    OSCConfig,
    OSCObserverConfig,
    load_controller_config,
)
from controllers.jacobian_transpose import JacobianTransposeController
from controllers.mpc import MPCController
from controllers.nominal import NominalModel
from controllers.observer import ObserverOSC
from controllers.osc import OperationalSpaceController
from controllers.spline_pd import JointSplineController
from puma_env.resources import configs_dir
from puma_env.robot_model import RobotModelName, load_robot_model

ControllerName = Literal[
    "osc", "osc_friction", "osc_observer", "jacobian_transpose", "spline_pd", "computed_torque", "mpc"
]
"""The names ``make_controller`` builds, as a type."""
CONTROLLER_NAMES: tuple[str, ...] = get_args(ControllerName)
"""The names ``make_controller`` builds, each from ``CONFIG_DIR/<name>.yaml``."""
CONFIG_DIR = configs_dir() / "controllers"
"""The shipped controller configs (``configs/controllers`` of a checkout, package data once installed)."""
Controller = (
    OperationalSpaceController
    | ObserverOSC
    | JacobianTransposeController
    | JointSplineController
    | ComputedTorqueController
    | MPCController
)


def make_controller(
    name: ControllerName,
    config_dir: str | Path | None = None,
    model: RobotModelName | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> Controller:
    """The controller ``name`` built from ``<config_dir>/<name>.yaml`` (default: ``CONFIG_DIR``), on
    the robot model ``model`` (``puma_env.robot_model``: "seed", "pumasim" or a model file; None is
    "seed"): its kinematics, M, C, G and friction. ``overrides`` changes settings of the file's
    config, checked as the file's are: ``make_controller("osc", overrides={"kp": (100, 100, 100)})``.

    ``name`` is one of ``CONTROLLER_NAMES``: "osc", "osc_friction", "osc_observer",
    "jacobian_transpose", "spline_pd", "computed_torque", "mpc"; another raises ``ValueError``."""
    if name not in CONTROLLER_NAMES:
        raise ValueError(f"unknown controller {name!r}; valid: {', '.join(CONTROLLER_NAMES)}")
    if config_dir is not None and not isinstance(config_dir, (str, os.PathLike)):
        raise ValueError(f"config_dir must be a directory path or None, got {config_dir!r}")
    directory = CONFIG_DIR if config_dir is None else Path(config_dir)
    config = load_controller_config(directory / f"{name}.yaml")
    if overrides is not None:
        config = with_overrides(config, overrides, name)
    nominal = None if model is None else NominalModel(load_robot_model(model))
    if isinstance(config, MPCConfig):
        return MPCController(config, nominal)
    if isinstance(config, ComputedTorqueConfig):
        return ComputedTorqueController(config, nominal)
    if isinstance(config, OSCObserverConfig):
        return ObserverOSC(config, nominal)
    if isinstance(config, OSCConfig):
        return OperationalSpaceController(config, nominal)
    if isinstance(config, JTConfig):
        return JacobianTransposeController(config, nominal)
    return JointSplineController(config, nominal)


def with_overrides(config: Any, overrides: Mapping[str, Any], name: str) -> Any:
    """``config`` with the settings of ``overrides`` replaced (``dataclasses.replace``: the config's
    own checks run on the new values); ``ValueError`` naming a setting the config does not have."""
    if not isinstance(overrides, Mapping):
        raise ValueError(f"overrides must be a mapping of settings to values, got {overrides!r}")
    settings = [f.name for f in dataclasses.fields(config)]
    unknown = [key for key in overrides if key not in settings]
    if unknown:
        raise ValueError(f"{name} has no setting {', '.join(map(repr, unknown))}; its settings: {', '.join(settings)}")
    return dataclasses.replace(config, **overrides)
