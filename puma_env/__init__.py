"""puma-env: a planar PUMA 560 in MuJoCo, the lab's kinematics, trajectories and tracking env.

Importing the package registers ``PumaTrack-v0`` with Gymnasium. The public classes and functions,
and the submodules of the API reference (``env``, ``vector``, ``sb3``, ``kinematics``, ``model``,
``trajectories``, ``rewards``, ``plants``, ``robot_model``, ``identification``, ``rendering``,
``resources``), are reachable from the top level (``puma_env.PumaTrackEnv``,
``puma_env.model.joint_ranges``, ``from puma_env import load_model``); they are imported on first
use, so ``import puma_env`` loads neither MuJoCo nor the optional stable-baselines3
(``PumaTrackSB3VecEnv`` and ``sb3`` need the ``rl`` extra).
"""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType
from typing import TYPE_CHECKING

from gymnasium.envs.registration import register, registry

if TYPE_CHECKING:
    from puma_env import (
        env,
        identification,
        kinematics,
        model,
        plants,
        rendering,
        resources,
        rewards,
        robot_model,
        trajectories,
        vector,
    )
    from puma_env.env import PumaTrackEnv
    from puma_env.model import load_model
    from puma_env.sb3 import PumaTrackSB3VecEnv
    from puma_env.vector import PumaTrackVectorEnv

__version__ = "0.1.0"
"""The package's version."""

ENV_ID = "PumaTrack-v0"
"""The id importing the package registers with Gymnasium: ``gym.make(ENV_ID)``, ``gym.make_vec(ENV_ID, n)``."""

if ENV_ID not in registry:
    # The episode length comes from the trajectory (truncation inside the env), so no TimeLimit.
    # No passive env checker by default: Gymnasium's (1.4) marks the first reset checked before it
    # runs, so after a refused first reset (a bad seed or option) every later first step fails with a
    # TypeError, however the env is reset again. The tests run Gymnasium's full check_env on the env;
    # gym.make(ENV_ID, disable_env_checker=False) adds the passive checker.
    register(
        id=ENV_ID,
        entry_point="puma_env.env:PumaTrackEnv",
        vector_entry_point="puma_env.vector:PumaTrackVectorEnv",
        disable_env_checker=True,
    )

# Public name -> the module that defines it (the name itself for a submodule).
_LAZY: dict[str, str] = {
    "PumaTrackEnv": "puma_env.env",
    "PumaTrackVectorEnv": "puma_env.vector",
    "PumaTrackSB3VecEnv": "puma_env.sb3",
    "load_model": "puma_env.model",
    **{name: f"puma_env.{name}" for name in (
        "env", "vector", "sb3", "kinematics", "model", "trajectories", "rewards", "plants", "robot_model",
        "identification", "rendering", "resources",
    )},
}  # fmt: skip

# Only ``PumaTrackSB3VecEnv`` needs stable-baselines3; found (not imported) here, so that ``dir()``,
# ``help(puma_env)`` and ``from puma_env import *`` list only names that resolve in this installation.
_HAS_SB3 = importlib.util.find_spec("stable_baselines3") is not None

__all__ = [
    "ENV_ID",
    "PumaTrackEnv",
    "PumaTrackVectorEnv",
    "__version__",
    "env",
    "identification",
    "kinematics",
    "load_model",
    "model",
    "plants",
    "rendering",
    "resources",
    "rewards",
    "robot_model",
    "trajectories",
    "vector",
]
if _HAS_SB3:
    __all__ += ["PumaTrackSB3VecEnv", "sb3"]


def __getattr__(name: str) -> object:
    """Import a public name of ``_LAZY`` on first use (PEP 562) and keep it as a module attribute."""
    module_name = _LAZY.get(name)
    if module_name is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    if name in ("PumaTrackSB3VecEnv", "sb3") and not _HAS_SB3:
        raise ModuleNotFoundError(
            f"{__name__}.{name} needs stable-baselines3, which is not installed; "
            "install the 'rl' extra: pip install 'puma-env[rl]'",
            name="stable_baselines3",
        )
    module: ModuleType = importlib.import_module(module_name)
    value: object = module if module_name == f"{__name__}.{name}" else getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The module's attributes and the public names not imported yet."""
    return sorted(set(globals()) | set(__all__))
