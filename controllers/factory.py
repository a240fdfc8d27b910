"""Controllers by name, from the YAML files of ``configs/controllers`` (shipped with the package)."""

from __future__ import annotations

from pathlib import Path
from typing import Literal, get_args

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
from controllers.observer import ObserverOSC
from controllers.osc import OperationalSpaceController
from controllers.spline_pd import JointSplineController
from puma_env.resources import configs_dir

ControllerName = Literal[
    "osc", "osc_friction", "osc_observer", "jacobian_transpose", "spline_pd", "computed_torque", "mpc"
]
CONTROLLER_NAMES: tuple[str, ...] = get_args(ControllerName)
CONFIG_DIR = configs_dir() / "controllers"
Controller = (
    OperationalSpaceController
    | ObserverOSC
    | JacobianTransposeController
    | JointSplineController
    | ComputedTorqueController
    | MPCController
)


def make_controller(name: ControllerName, config_dir: str | Path | None = None) -> Controller:
    """The controller ``name`` built from ``<config_dir>/<name>.yaml`` (default: ``CONFIG_DIR``)."""
    if name not in CONTROLLER_NAMES:
        raise ValueError(f"unknown controller {name!r}; valid: {', '.join(CONTROLLER_NAMES)}")
    directory = CONFIG_DIR if config_dir is None else Path(config_dir)
    config = load_controller_config(directory / f"{name}.yaml")
    if isinstance(config, MPCConfig):
        return MPCController(config)
    if isinstance(config, ComputedTorqueConfig):
        return ComputedTorqueController(config)
    if isinstance(config, OSCObserverConfig):
        return ObserverOSC(config)
    if isinstance(config, OSCConfig):
        return OperationalSpaceController(config)
    if isinstance(config, JTConfig):
        return JacobianTransposeController(config)
    return JointSplineController(config)
