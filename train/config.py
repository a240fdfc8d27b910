"""The typed, frozen configuration of a ``puma-train`` run, loaded from YAML.

A config file has three parts: ``env`` (the ``PumaTrack-v0`` arguments), ``sac`` (the SAC
hyperparameters and ``policy_kwargs``) and the run settings at the top level::

    env:
      action_mode: torque
    sac:
      gamma: 0.98
      policy_kwargs: {net_arch: [256, 256], activation: relu}
    total_steps: 150000
    out_dir: runs/sac_torque

Every key not given takes the default of its dataclass field below. ``load_config`` rejects an
unknown key anywhere (``sac.learning_rat``) and a wrong value (wrong type, negative step count,
unknown activation) with a ``ValueError`` that names the dotted path and lists what is valid,
before anything is trained. Command-line overrides ``KEY.PATH=VALUE`` are parsed with
``yaml.safe_load`` (so ``1e-4`` or ``[64, 64]`` work) and validated the same way.

Numbers written like ``3e-4`` are strings to YAML 1.1 (PyYAML wants ``3.0e-4``); float fields
accept such numeric strings, integer fields accept only integers.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

import yaml

from puma_env.env import RANDOM_TRAJECTORY
from puma_env.rewards import RewardWeights
from train.algorithms import AlgorithmName
from train.yaml_overrides import apply_overrides, read_yaml

ActionMode = Literal["torque", "residual"]
ResidualControllerName = Literal["osc", "osc_friction", "osc_observer"]
Activation = Literal["relu", "tanh", "elu", "leaky_relu", "gelu", "silu"]
VecEnvKind = Literal["native", "dummy", "subproc"]
Device = Literal["cpu", "cuda", "auto"]
LearningRateSchedule = Literal["constant", "linear"]

ACTIVATIONS: tuple[str, ...] = get_args(Activation)


def _fail(name: str, expected: str, value: object) -> typing.NoReturn:
    raise ValueError(f"{name}: expected {expected}, got {value!r}")


def _at_least(name: str, value: float, minimum: float) -> None:
    if value < minimum:
        _fail(name, f"{'an integer' if isinstance(value, int) else 'a number'} >= {minimum}", value)


def _check_range(name: str, value: tuple[float, float] | None) -> None:
    if value is not None and not (0.0 <= value[0] <= value[1]):
        _fail(name, "a pair [low, high] with 0 <= low <= high", list(value))


DISTRIBUTION_KEY = "distribution"  # env.trajectory: {distribution: {<PathDistribution field>: value}}


def path_distribution(trajectory: Mapping[str, Any]) -> Any:
    """The ``PathDistribution`` of a ``{"distribution": {...}}`` trajectory config."""
    from puma_env.trajectories.sampler import PathDistribution

    extra = sorted(set(trajectory) - {DISTRIBUTION_KEY})
    ranges = trajectory[DISTRIBUTION_KEY]
    if extra or not isinstance(ranges, Mapping):
        raise ValueError(f"expected {{distribution: {{<range>: [low, high], ...}}}}, got {trajectory!r}")
    return PathDistribution.from_mapping(ranges)


def env_trajectory(trajectory: str | Mapping[str, Any]) -> Any:
    """The env's ``trajectory`` argument for a config's: a ``PathDistribution`` for a distribution
    config, the name or mapping itself otherwise."""
    if isinstance(trajectory, Mapping) and DISTRIBUTION_KEY in trajectory:
        return path_distribution(trajectory)
    return trajectory


@dataclass(frozen=True)
class EnvConfig:
    """``PumaTrack-v0`` keyword arguments (see ``puma_env.env.PumaTrackEnv``).

    ``residual_controller`` names the base controller of residual mode, built with
    ``controllers.make_controller``; it is ignored in torque mode. ``trajectory`` is a preset name
    (``puma_env.trajectories.PRESET_NAMES``), ``"random"`` (a new sampled path every episode: the
    task distribution), ``{"distribution": {...}}`` (the same with some of
    ``puma_env.trajectories.PathDistribution``'s ranges changed, e.g. ``{speed: [0.05, 0.3]}``) or
    a mapping for ``trajectory_from_config``.
    """

    trajectory: str | dict[str, Any] = "blended_circles"
    frame_skip: int = 10
    friction_scale: float = 1.0
    payload: float = 0.0  # kg
    torque_noise_scale: float = 0.0
    observation_noise_scale: float = 0.0
    reward_weights: RewardWeights = field(default_factory=RewardWeights)
    reset_noise_scale: float = 1e-3  # rad, rad/s
    max_position_error: float = 0.3  # m
    action_mode: ActionMode = "torque"
    residual_scale: float = 0.1
    residual_controller: ResidualControllerName = "osc"
    payload_range: tuple[float, float] | None = None  # kg
    friction_scale_range: tuple[float, float] | None = None
    observe_previous_action: bool = False
    observe_error_integral: bool = False
    error_observation_gain: float = 1.0

    def __post_init__(self) -> None:
        _at_least("frame_skip", self.frame_skip, 1)
        for name in ("friction_scale", "payload", "torque_noise_scale", "observation_noise_scale",
                     "reset_noise_scale", "residual_scale"):  # fmt: skip
            _at_least(name, getattr(self, name), 0.0)
        if self.max_position_error <= 0:
            _fail("max_position_error", "a number > 0 [m]", self.max_position_error)
        if self.error_observation_gain <= 0:  # non-finite numbers are refused when the config is read
            _fail("error_observation_gain", "a number > 0", self.error_observation_gain)
        _check_range("payload_range", self.payload_range)
        _check_range("friction_scale_range", self.friction_scale_range)
        self._check_trajectory()

    def _check_trajectory(self) -> None:
        from puma_env.trajectories import PRESET_NAMES, trajectory_from_config

        if isinstance(self.trajectory, str):
            if self.trajectory not in (*PRESET_NAMES, RANDOM_TRAJECTORY):
                names = [*PRESET_NAMES, RANDOM_TRAJECTORY]
                _fail("trajectory", f"a preset name, one of {names}, or a mapping", self.trajectory)
            return
        # A frozen config must not share a mutable mapping with its caller.
        object.__setattr__(self, "trajectory", copy.deepcopy(self.trajectory))
        if DISTRIBUTION_KEY in self.trajectory:
            try:
                path_distribution(self.trajectory)
            except (ValueError, TypeError) as error:
                raise ValueError(f"trajectory: {error}") from None
            return
        try:
            trajectory_from_config(self.trajectory)
        except (ValueError, TypeError, KeyError) as error:
            raise ValueError(f"trajectory: {error}") from None


@dataclass(frozen=True)
class PolicyConfig:
    """SB3 ``policy_kwargs``: hidden layer sizes of actor and critics, and their activation.

    ``zero_initial_mean`` (not an SB3 argument) sets the actor's last layer, the action mean, to
    zero at the start, so the deterministic policy starts at action 0: in residual mode, the base
    controller alone.
    """

    net_arch: tuple[int, ...] = (256, 256)
    activation: Activation = "relu"
    zero_initial_mean: bool = False

    def __post_init__(self) -> None:
        if not self.net_arch or any(n < 1 for n in self.net_arch):
            _fail("net_arch", "a non-empty list of layer sizes >= 1", list(self.net_arch))


@dataclass(frozen=True)
class SACConfig:
    """SB3 ``SAC`` hyperparameters (defaults: SB3's, except the buffer bounded to 300k for memory).

    ``ent_coef`` is a number > 0, ``"auto"`` or ``"auto_<initial value>"``; ``gradient_steps``
    is >= 1 or -1 (as many as env steps were collected). ``learning_rate_schedule``: ``"constant"``
    (SB3's default) or ``"linear"``, from ``learning_rate`` down to 0 at ``total_steps`` (SB3's
    ``LinearSchedule`` on its progress, as RL Zoo's ``lin_<rate>``). ``target_entropy``: the
    entropy the learned ``ent_coef`` steers the policy to [nats], ``"auto"`` (SB3's: minus the
    action size, -3 here) or a number; lower means less exploration noise around the mean action.
    """

    learning_rate: float = 3e-4
    learning_rate_schedule: LearningRateSchedule = "constant"
    buffer_size: int = 300_000
    learning_starts: int = 100
    batch_size: int = 256
    tau: float = 0.005
    gamma: float = 0.99
    train_freq: int = 1
    gradient_steps: int = 1
    ent_coef: float | str = "auto"
    target_entropy: float | str = "auto"
    policy_kwargs: PolicyConfig = field(default_factory=PolicyConfig)

    def __post_init__(self) -> None:
        if self.learning_rate <= 0:
            _fail("learning_rate", "a number > 0", self.learning_rate)
        _at_least("buffer_size", self.buffer_size, 1)
        _at_least("learning_starts", self.learning_starts, 0)
        _at_least("batch_size", self.batch_size, 1)
        if self.batch_size > self.buffer_size:
            _fail("batch_size", f"at most buffer_size = {self.buffer_size}", self.batch_size)
        if not 0.0 < self.tau <= 1.0:
            _fail("tau", "a number in (0, 1]", self.tau)
        if not 0.0 <= self.gamma < 1.0:
            _fail("gamma", "a number in [0, 1)", self.gamma)
        _at_least("train_freq", self.train_freq, 1)
        if self.gradient_steps < 1 and self.gradient_steps != -1:
            _fail("gradient_steps", "an integer >= 1 or -1", self.gradient_steps)
        self._check_ent_coef()
        if isinstance(self.target_entropy, str) and self.target_entropy != "auto":
            _fail("target_entropy", "a finite number or 'auto'", self.target_entropy)

    def _check_ent_coef(self) -> None:
        expected = "a number > 0, 'auto' or 'auto_<initial value > 0>'"
        value = self.ent_coef
        if isinstance(value, str):
            if value == "auto":
                return
            initial = value.removeprefix("auto_") if value.startswith("auto_") else None
            try:
                ok = initial is not None and float(initial) > 0
            except ValueError:
                ok = False
            if not ok:
                _fail("ent_coef", expected, value)
        elif value <= 0:
            _fail("ent_coef", expected, value)


@dataclass(frozen=True)
class TrainConfig:
    """A whole ``puma-train`` run. Frequencies count env steps (summed over the ``n_envs`` envs).
    ``algorithm`` picks SB3's SAC or sb3-contrib's TQC or CrossQ (``train.algorithms``); the ``sac``
    section holds the hyperparameters all three share (CrossQ ignores ``tau``: it has no target net).
    ``max_minutes`` ends the training early, as a finished run, once that much wall time has passed
    (a budget on a shared machine; ``total_steps`` stays the step budget)."""

    algorithm: AlgorithmName = "sac"
    env: EnvConfig = field(default_factory=EnvConfig)
    sac: SACConfig = field(default_factory=SACConfig)
    total_steps: int = 150_000
    seed: int = 0
    n_envs: int = 1
    vec_env: VecEnvKind = "native"
    eval_freq: int = 10_000
    n_eval_episodes: int = 1
    checkpoint_freq: int = 25_000
    save_replay_buffer: bool = True
    out_dir: str = "runs/sac"
    device: Device = "cpu"
    progress_bar: bool = True
    max_minutes: float | None = None

    def __post_init__(self) -> None:
        if self.max_minutes is not None and not self.max_minutes > 0:
            _fail("max_minutes", "a number > 0 or null", self.max_minutes)
        for name in ("total_steps", "n_envs", "eval_freq", "n_eval_episodes", "checkpoint_freq"):
            _at_least(name, getattr(self, name), 1)
        _at_least("seed", self.seed, 0)
        if not self.out_dir.strip():
            _fail("out_dir", "a non-empty folder name", self.out_dir)


# The config's own dataclasses name the failing field first in their messages; a foreign one
# (RewardWeights) words its own, so its messages get ``path: `` in front.
_OWN_SECTIONS = (EnvConfig, PolicyConfig, SACConfig, TrainConfig)


# --- conversion from plain YAML data --------------------------------------------------------------


_PLURAL = {int: "integers", float: "numbers", str: "strings"}


def _type_name(tp: Any) -> str:
    origin = get_origin(tp)
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(tp))
    if origin in (Union, types.UnionType):
        return " or ".join(_type_name(a) for a in get_args(tp))
    if tp is type(None):
        return "null"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    if origin is tuple:
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_PLURAL.get(args[0], _type_name(args[0]))}"
        if len(set(args)) == 1:
            return f"a list of {len(args)} {_PLURAL.get(args[0], _type_name(args[0]))}"
        return f"a list of {len(args)} ({', '.join(_type_name(a) for a in args)})"
    if origin is dict:
        return "a mapping"
    return {bool: "true/false", int: "an integer", float: "a finite number", str: "a string"}.get(tp, str(tp))


def _convert(tp: Any, value: Any, path: str) -> Any:
    origin = get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        return from_mapping(tp, value, path)
    if origin is Literal:
        if value in get_args(tp) and isinstance(value, str):
            return value
        _fail(path, _type_name(tp), value)
    if origin in (Union, types.UnionType):
        for option in get_args(tp):
            try:
                return _convert(option, value, path)
            except ValueError:
                continue
        _fail(path, _type_name(tp), value)
    if tp is type(None):
        if value is None:
            return None
        _fail(path, "null", value)
    if tp is bool:
        if isinstance(value, bool):
            return value
        _fail(path, "true or false", value)
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        _fail(path, "an integer", value)
    if tp is float:
        return _to_float(value, path)
    if tp is str:
        if isinstance(value, str):
            return value
        _fail(path, "a string", value)
    if origin is tuple:
        return _to_tuple(tp, value, path)
    if origin is dict:
        if isinstance(value, Mapping) and all(isinstance(k, str) for k in value):
            return dict(value)
        _fail(path, "a mapping with string keys", value)
    raise TypeError(f"{path}: config field type {tp!r} is not supported")  # a bug in this module


def _to_float(value: Any, path: str) -> float:
    number: float | None = None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        number = float(value)
    elif isinstance(value, str):  # YAML 1.1 reads 3e-4 as a string
        try:
            number = float(value)
        except ValueError:
            number = None
    if number is None or not math.isfinite(number):
        _fail(path, "a finite number", value)
    return number


def _to_tuple(tp: Any, value: Any, path: str) -> tuple[Any, ...]:
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        _fail(path, _type_name(tp), value)
    args = get_args(tp)
    if len(args) == 2 and args[1] is Ellipsis:
        element_types = [args[0]] * len(value)
    elif len(args) == len(value):
        element_types = list(args)
    else:
        _fail(path, _type_name(tp), value)
    return tuple(_convert(t, v, f"{path}[{i}]") for i, (t, v) in enumerate(zip(element_types, value, strict=True)))


def from_mapping(cls: type, data: Any, path: str = "") -> Any:
    """Build the frozen dataclass ``cls`` from plain data; ``path`` is its dotted prefix in errors."""
    where = f"'{path}'" if path else "the top level"
    valid = [f.name for f in fields(cls)]
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        _fail(path or "config", f"a mapping with keys {valid}", data)
    unknown = [key for key in data if key not in valid]
    if unknown:
        key = unknown[0]
        dotted = f"{path}.{key}" if path else str(key)
        raise ValueError(f"unknown config key '{dotted}'; valid keys at {where}: {', '.join(valid)}")
    hints = get_type_hints(cls)
    prefix = f"{path}." if path else ""
    kwargs = {key: _convert(hints[key], value, prefix + key) for key, value in data.items()}
    try:
        return cls(**kwargs)
    except ValueError as error:
        if cls in _OWN_SECTIONS:
            raise ValueError(f"{prefix}{error}") from None
        raise ValueError(f"{path}: {error}") from None


# --- YAML files and overrides ---------------------------------------------------------------------


def load_config(path: str | Path, overrides: Sequence[str] = (), out_dir: str | None = None) -> TrainConfig:
    """Read, override and validate a ``TrainConfig``; ``out_dir`` (``--out``) wins over the file's."""
    data = apply_overrides(read_yaml(path), overrides)
    if out_dir is not None:
        data["out_dir"] = out_dir
    return from_mapping(TrainConfig, data)


def to_dict(config: Any) -> Any:
    """Plain YAML-safe data of a config (tuples as lists), the inverse of ``from_mapping``."""
    if dataclasses.is_dataclass(config) and not isinstance(config, type):
        return {f.name: to_dict(getattr(config, f.name)) for f in fields(config)}
    if isinstance(config, (list, tuple)):
        return [to_dict(v) for v in config]
    if isinstance(config, dict):
        return {k: to_dict(v) for k, v in config.items()}
    return config


def dump_config(config: TrainConfig) -> str:
    """The resolved config as YAML text that ``load_config`` reads back to an equal config."""
    return yaml.safe_dump(to_dict(config), sort_keys=False)


def reference(cls: type = TrainConfig, path: str = "") -> list[str]:
    """One line per config key: dotted path, type and default (for ``--help``)."""
    lines: list[str] = []
    hints = get_type_hints(cls)
    for f in fields(cls):
        dotted = f"{path}{f.name}"
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            lines.extend(reference(tp, dotted + "."))
            continue
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        lines.append(f"{dotted} ({_type_name(tp)}; default {json.dumps(to_dict(default))})")
    return lines
