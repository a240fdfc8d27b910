"""The controllers ``puma-eval`` runs, by name: the analytic baselines and learned policies (SAC, PPO ...).

Learned policies: ``policies/<name>/model.zip`` (shipped with the package, ``puma_env.resources``)
and any ``--policy PATH`` (named after the model's folder, ``policy_name``). A ``config.yaml`` beside the model (the
resolved training config) gives the algorithm and the action mode: ``env.action_mode``, and for
``residual`` ``env.residual_controller`` and ``env.residual_scale``; also the control rate
(``env.frame_skip`` / ``env.control_dt``) and the observation (``env.observe_*``) the policy
was trained at. Everything else comes from the scenario (trajectory, payload, friction, noise,
reward), so that every controller is scored on the same plant; domain-randomization ranges of the
training config are not used. A policy trained on normalized observations acts on them here too:
``load_policy`` applies the ``VecNormalize`` statistics saved beside the model (``vecnormalize.pkl``;
an RL Zoo run's ``<env id>/vecnormalize.pkl``), as ``train.algorithms.load_policy`` describes. A
model whose observation or action differs in size from the env its config gives (a model.zip
copied without its config.yaml) is refused when it loads, in one line. Without a config, the
algorithm is the one whose policy class the zip records (``saved_algorithm``), in torque mode.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import zipfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

from puma_env.resources import policies_dir
from puma_env.robot_model import load_robot_model
from puma_env.yaml_files import YAMLFileError, read_yaml_file
from train.algorithms import (
    ALGORITHM_NAMES,
    VEC_NORMALIZE_FILE,
    normalized_policy,
    read_vec_normalize,
    vec_normalize_file,
)
from train.algorithms import load_policy as load_sb3_model

BASELINES: tuple[str, ...] = (
    "osc", "osc_friction", "osc_observer", "jacobian_transpose", "spline_pd", "computed_torque", "mpc"
)  # fmt: skip
# The default run (no --controllers) plays these only on some scenarios; ``--controllers NAME``
# plays them everywhere. The MPC: one QP per env and step would add its cost on every path of the
# run (``benchmarks/RESULTS.md``). The policy trained for a tracker: it is for the course simulator's
# rows (``--scenarios pumasim pumasim_tracker``), so the default scenarios leave it out.
DEFAULT_RUN_SCENARIOS: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {"mpc": ("nominal", "circle"), "ppo_torque_tracker": ("pumasim", "pumasim_tracker")}
)
# ``NAME@MODEL``: a baseline on a robot model other than the seed's (``make_controller(NAME, model=MODEL)``;
# MODEL is "seed", "pumasim" or a model file, ``puma_env.robot_model``).
MODEL_SEPARATOR = "@"
POLICIES_DIR = policies_dir()
SHIPPED_POLICIES: tuple[str, ...] = ("sac_torque", "sac_residual", "ppo_torque", "ppo_torque_tracker")
ActionMode = Literal["torque", "residual"]
Kind = Literal["analytic", "learned", "user"]  # learned: a SB3 model (SAC, PPO, TQC, CrossQ)
# Keys of a policy's training config (``env`` section) that define how the policy acts; the
# scenario defines everything else.
_POLICY_ENV_KEYS = (
    "action_mode", "residual_controller", "residual_scale", "frame_skip", "control_dt", "observe_previous_action",
    "observe_error_integral", "error_observation_gain",
)  # fmt: skip


class UsageError(ValueError):
    """A bad command line: reported on one line, exit code 2."""


@dataclass(frozen=True)
class ControllerSpec:
    """A controller by name: an analytic baseline (``controllers.make_controller(name)``), a learned
    policy's model (SAC, PPO, TQC, CrossQ) with the env settings it acts under (``env_overrides``:
    action mode, control rate), or a user's controller (``factory``: builds a fresh one per batch,
    ``train.evaluation.user_controllers``)."""

    name: str
    kind: Kind = "analytic"
    path: Path | None = None
    env_overrides: Mapping[str, Any] = field(default_factory=dict)
    algorithm: str = "sac"  # the SB3 class of a learned policy (``train.algorithms``)
    factory: Callable[[], Any] | None = field(default=None, compare=False)
    only_scenarios: tuple[str, ...] | None = None  # play only these scenarios (None: every one)
    config: Path | None = None  # the training config the env overrides come from (None: none found)

    def plays(self, scenario: str) -> bool:
        """Whether this controller plays ``scenario`` (``only_scenarios``)."""
        return self.only_scenarios is None or scenario in self.only_scenarios

    def build(self) -> Any:
        """A fresh controller of a user's spec."""
        if self.factory is None:
            raise ValueError(f"controller {self.name!r} is not a user's controller (kind {self.kind!r})")
        return self.factory()

    def __post_init__(self) -> None:
        object.__setattr__(self, "env_overrides", MappingProxyType(dict(self.env_overrides)))

    @property
    def action_mode(self) -> ActionMode:
        return self.env_overrides.get("action_mode", "torque")

    def describe(self) -> str:
        if self.kind != "learned":
            return self.name
        mode = self.action_mode
        if mode == "residual":
            base = self.env_overrides.get("residual_controller", "osc")
            mode += f" on {base}, scale {self.env_overrides.get('residual_scale', 0.1)}"
        return f"{self.name} ({self.algorithm.upper()}, {mode}, {shown_path(self.path)})"


def on_model(name: str) -> tuple[str, str | None]:
    """(baseline, robot model) of ``NAME@MODEL``; (name, None) for a name without a model."""
    base, separator, model = name.partition(MODEL_SEPARATOR)
    return (base, model) if separator else (name, None)


def model_spec(name: str, learned: Mapping[str, ControllerSpec] = MappingProxyType({})) -> ControllerSpec:
    """The spec ``NAME@MODEL``: a baseline built on a robot model, or a learned policy of ``learned``
    on a robot that believes MODEL (the env's ``robot_model``: its encoders' tip through MODEL's
    kinematics; a residual policy's base controller built on MODEL too). UsageError for a bad name
    or model."""
    base, model = on_model(name)
    policy = learned.get(base)
    if base not in BASELINES and (policy is None or policy.kind != "learned"):
        names = ", ".join([*BASELINES, *(n for n, s in learned.items() if s.kind == "learned")])
        what = f"NAME {base} is no baseline or learned policy" if base else "no NAME before '@'"
        raise UsageError(f"controller {name}: {what}; NAME@MODEL takes one of {names}")
    if not model:
        raise UsageError(f"controller {name}: no MODEL after '@'; NAME@MODEL takes seed, pumasim or a model file")
    try:
        load_robot_model(model)
    except ValueError as error:
        raise UsageError(f"controller {name}: {error}") from None
    if policy is None:
        return ControllerSpec(name)
    return replace(policy, name=name, env_overrides={**policy.env_overrides, "robot_model": model})


def shown_path(path: Path | None) -> str:
    """A model's path as a user reads it: a shipped policy's inside the package
    (``shipped: policies/<name>/model.zip``), another relative to the current folder when it is
    below it, else whole."""
    if path is None:
        return "no file"
    for root, label in ((POLICIES_DIR.resolve(), "shipped: policies/"), (Path.cwd().resolve(), "")):
        try:
            return f"{label}{path.resolve().relative_to(root).as_posix()}"
        except ValueError:
            continue
    return str(path)


def sb3_available() -> bool:
    return importlib.util.find_spec("stable_baselines3") is not None


def _zoo_yaml(path: Path) -> Any:
    """An RL Zoo ``args.yml`` (``yaml.dump`` of an ``OrderedDict``), read without running code."""
    import yaml

    class ZooLoader(yaml.SafeLoader):
        pass

    def ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[Any, Any]:
        (pairs,) = loader.construct_sequence(node, deep=True)  # type: ignore[arg-type]
        return dict(pairs)

    ZooLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", ordered_dict)
    return read_yaml_file(path, loader=ZooLoader)


def _policy_config(model_path: Path) -> tuple[Path | None, Any]:
    """The training config of a model: ``config.yaml`` beside it (``puma-train``), or in the run
    folder above a ``best/`` or ``checkpoints/`` model; else an RL Zoo run's ``<env id>/args.yml``
    beside it, as ``{"algorithm": algo, "env": env_kwargs}``; (None, {}) when there is none."""
    config_path = model_path.parent / "config.yaml"
    if not config_path.is_file() and model_path.parent.name in ("best", "checkpoints"):
        config_path = model_path.parent.parent / "config.yaml"
    try:
        if config_path.is_file():
            return config_path, read_yaml_file(config_path) or {}
        for args_path in sorted(model_path.parent.glob("*/args.yml")):
            args = _zoo_yaml(args_path)
            if isinstance(args, Mapping) and "algo" in args:
                return args_path, {"algorithm": args["algo"], "env": args.get("env_kwargs") or {}}
    except YAMLFileError as error:
        raise UsageError(str(error)) from None
    return None, {}


# SB3 saves a model's policy class in its zip: the class each algorithm trains (PPO's is SB3's
# actor-critic policy; A2C's too, which puma-eval does not load).
POLICY_CLASS_ALGORITHMS = {
    "SACPolicy": "sac", "ActorCriticPolicy": "ppo", "TQCPolicy": "tqc", "CrossQPolicy": "crossq",
}  # fmt: skip


def saved_algorithm(model_path: Path) -> str | None:
    """The algorithm whose policy class the SB3 zip at ``model_path`` records (its ``data``
    entry's ``policy_class``), None where it records none of ``POLICY_CLASS_ALGORITHMS``."""
    try:
        with zipfile.ZipFile(model_path) as archive:
            data = json.loads(archive.read("data"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None
    saved = data.get("policy_class") if isinstance(data, Mapping) else None
    constructor = saved.get("__init__", "") if isinstance(saved, Mapping) else ""
    match = re.match(r"<function (\w+)\.__init__", constructor if isinstance(constructor, str) else "")
    return POLICY_CLASS_ALGORITHMS.get(match.group(1)) if match else None


def _read_policy_config(model_path: Path) -> tuple[dict[str, Any], str, Path | None]:
    """The ``env`` overrides, the algorithm and the file of a model's training config
    (``_policy_config``); without one, torque mode and the zip's algorithm (``saved_algorithm``,
    else SAC), and None."""
    config_path, config = _policy_config(model_path)
    if config_path is None:
        return {}, saved_algorithm(model_path) or "sac", None
    env = config.get("env", {}) if isinstance(config, Mapping) else {}
    if not isinstance(env, Mapping):
        raise UsageError(f"{config_path}: 'env' must be a mapping, got {type(env).__name__}")
    overrides = {k: env[k] for k in _POLICY_ENV_KEYS if env.get(k) is not None}
    mode = overrides.get("action_mode", "torque")
    if mode not in ("torque", "residual"):
        raise UsageError(f"{config_path}: env.action_mode must be 'torque' or 'residual', got {mode!r}")
    if mode == "residual":
        overrides.setdefault("residual_controller", "osc")
        base = overrides["residual_controller"]
        if base not in BASELINES:
            raise UsageError(f"{config_path}: env.residual_controller {base!r} is not one of {', '.join(BASELINES)}")
    else:  # a torque-mode policy ignores any residual settings
        overrides.pop("residual_controller", None)
        overrides.pop("residual_scale", None)
    algorithm = config.get("algorithm", "sac") if isinstance(config, Mapping) else "sac"
    if algorithm not in ALGORITHM_NAMES:
        raise UsageError(f"{config_path}: algorithm must be one of {', '.join(ALGORITHM_NAMES)}, got {algorithm!r}")
    return overrides, algorithm, config_path


def model_file(model_path: str | os.PathLike[str]) -> Path:
    """The model.zip that ``--policy PATH`` names: the file itself, or the ``model.zip`` of a run or
    policy folder (what ``puma-train`` writes, with its ``config.yaml``)."""
    path = Path(model_path).expanduser().resolve()
    if path.is_dir():
        if (path / "model.zip").is_file():
            return path / "model.zip"
        seeds = sorted(p.parent.name for p in path.glob("seed_*/model.zip"))
        zips = sorted(p.name for p in path.glob("*.zip"))  # best/best_model.zip, checkpoints/sac_<N>_steps.zip
        hint = f"; its seed runs have one: {', '.join(seeds)}" if seeds else ""
        hint += f"; give one of its models as the file: {', '.join(zips)}" if zips else ""
        raise UsageError(f"--policy {model_path}: the folder holds no model.zip{hint}")
    if not path.is_file():
        raise UsageError(f"--policy {model_path}: no such model file or run folder (expected a SB3 model.zip)")
    return path


def model_archive(model_path: str | os.PathLike[str]) -> Path:
    """``model_file``, refused unless it is a zip archive (what SB3 saves): ``--policy`` on another
    file is one line before anything runs, not SB3's error once the run has started."""
    path = model_file(model_path)
    if not zipfile.is_zipfile(path):
        raise UsageError(f"--policy {model_path}: not a SB3 model.zip (not a zip archive)")
    return path


BEST_SUFFIX = ".best"  # RUN/best/best_model.zip is RUN.best: a run's best model, beside its model.zip (RUN)


def policy_name(model_path: Path) -> str:
    """A model's name in the scorecard: its folder's, or for the best model of a ``puma-train`` run
    (``RUN/best/best_model.zip``) the run's with ``.best`` (``RUN.best``), and for a checkpoint
    (``RUN/checkpoints/sac_<N>_steps.zip``) the run's with the file's (``RUN.sac_<N>_steps``), so
    that the best models and checkpoints of two runs are told apart, and from the runs' own
    ``model.zip`` (``RUN``)."""
    folder = model_path.parent
    if folder.name == "best" and folder.parent.name:
        return f"{folder.parent.name}{BEST_SUFFIX}"
    if folder.name == "checkpoints" and folder.parent.name:
        return f"{folder.parent.name}.{model_path.stem}"
    return folder.name


def policy_spec(model_path: str | os.PathLike[str], name: str | None = None) -> ControllerSpec:
    """A learned policy's model.zip (any algorithm of ``train.algorithms``; or a run folder,
    ``model_file``) as a controller; its name defaults to ``policy_name``: the model's folder name,
    ``RUN.best`` for a run's best model and ``RUN.sac_<N>_steps`` for a checkpoint."""
    path = model_file(model_path)
    overrides, algorithm, config = _read_policy_config(path)
    return ControllerSpec(name or policy_name(path), "learned", path, overrides, algorithm, config=config)


def discover_policies(folder: Path = POLICIES_DIR) -> tuple[list[ControllerSpec], list[str]]:
    """The shipped policies ``folder/<name>/model.zip`` (none when the folder does not exist), and
    one note per policy skipped for an unreadable config.yaml."""
    specs, notes = [], []
    if folder.is_dir():
        for path in sorted(folder.glob("*/model.zip")):
            try:
                specs.append(policy_spec(path))
            except (UsageError, OSError) as error:
                notes.append(f"skipping policy {path.parent.name}: {error}")
    return specs, notes


def normalization_file(model_path: Path) -> Path | None:
    """The ``VecNormalize`` statistics a model was trained with: ``puma-train``'s beside it
    (``train.algorithms.vec_normalize_file``), else an RL Zoo run's ``<env id>/vecnormalize.pkl``
    beside its ``args.yml``; None when it has none."""
    own = vec_normalize_file(model_path)
    if own.is_file():
        return own
    zoo = [p for p in sorted(model_path.parent.glob(f"*/{VEC_NORMALIZE_FILE}")) if (p.parent / "args.yml").is_file()]
    return zoo[0] if zoo else None


def policy_env_kwargs(spec: ControllerSpec) -> dict[str, Any]:
    """The env arguments a controller's spec sets (a learned policy's action mode, control rate and
    observation), a residual policy's base controller built on the robot model it runs on."""
    kwargs = dict(spec.env_overrides)
    base = kwargs.pop("residual_controller", None)
    if kwargs.get("action_mode") == "residual":
        from controllers import make_controller

        kwargs["residual_controller"] = make_controller(base or "osc", model=kwargs.get("robot_model", "seed"))
    return kwargs


def _loaded(spec: ControllerSpec, path: Path, load: Callable[[], Any], what: str) -> Any:
    """``load()``, or the one line of a file it cannot load: the file (``path``) and SB3's error."""
    try:
        return load()
    except Exception as error:  # SB3 and pickle raise what the file's contents make them raise
        reason = f"{type(error).__name__}: {' '.join(str(error).split())}"
        raise UsageError(f"{spec.name} ({shown_path(path)}): cannot load it as {what} ({reason})") from None


def _check_spaces(spec: ControllerSpec, model: Any) -> None:
    """UsageError unless the model observes and acts with as many entries as the env its training
    config gives (``policy_env_kwargs``): a model without its config.yaml, or beside another run's."""
    import gymnasium as gym

    import puma_env

    source = f"the env built from {shown_path(spec.config)}" if spec.config else "the env without a training config"
    try:
        env = gym.make(puma_env.ENV_ID, **policy_env_kwargs(spec))
    except ValueError as error:
        raise UsageError(f"{spec.name} ({shown_path(spec.path)}): {source}: {error}") from None
    mismatch = []
    for space, verb, verb_env in (("observation_space", "observes", "gives"), ("action_space", "acts with", "takes")):
        wanted, given = getattr(model, space).shape, getattr(env, space).shape
        if wanted != given:
            mismatch.append(f"the model {verb} {_entries(wanted)}, {source} {verb_env} {_entries(given)}")
    env.close()
    if mismatch:
        fix = "put the config.yaml of its training beside it"
        if spec.config is not None:
            fix = f"replace {shown_path(spec.config)} with the config.yaml of its training"
        raise UsageError(f"{spec.name} ({shown_path(spec.path)}): {'; '.join(mismatch)}: {fix}")


def _entries(shape: tuple[int, ...]) -> str:
    return f"{shape[0]} entries" if len(shape) == 1 else f"shape {shape}"


def load_policy(spec: ControllerSpec) -> Any:
    """The loaded model of a learned policy's spec (any algorithm of ``train.algorithms``), acting
    on observations normalized as in its training when it was (``normalization_file``); UsageError
    naming the file that does not load, or when the model's observation or action differs in size
    from the env its config gives (``_check_spaces``)."""
    path = spec.path
    if path is None:
        raise ValueError(f"controller {spec.name!r} has no model file")
    model = _loaded(spec, path, lambda: load_sb3_model(spec.algorithm, path), f"a {spec.algorithm.upper()} model")
    _check_spaces(spec, model)
    stats = normalization_file(path)
    if stats is None:
        return model
    return _loaded(spec, stats, lambda: normalized_policy(model, read_vec_normalize(stats)), "VecNormalize statistics")
