"""The typed, frozen configuration of a ``puma-train`` run, loaded from YAML.

A config file has these parts: ``env`` (the ``PumaTrack-v0`` arguments), ``sac`` (the SAC, TQC
and CrossQ hyperparameters and ``policy_kwargs``), ``ppo`` (PPO's), ``normalize`` (an optional
``VecNormalize``) and the run settings at the top level; ``algorithm`` picks the section used::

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
the project's YAML loader (``puma_env.yaml_files``: so ``1e-4`` or ``[64, 64]`` work) and validated
the same way. A resumed run starts from the run folder's own resolved config instead
(``resumed_config``).

That loader reads numbers written like ``3e-4`` as numbers, as YAML 1.2 does (PyYAML's YAML 1.1
wants ``3.0e-4``); float fields also accept such numeric strings, integer fields only integers.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args

import yaml

from puma_env.env import RANDOM_TRAJECTORY
from puma_env.options import INERTIA_SCALE_BOUNDS, SCALE_MAXIMA, range_holds, range_rule
from puma_env.rewards import RewardWeights
from puma_env.validation import number_rule, whole_rule
from train.algorithms import AlgorithmName
from train.training import typed_data
from train.training.artifacts import RunPaths
from train.training.seeding import check_seed
from train.training.typed_data import Section, fail, from_mapping, frozen, to_dict
from train.training.yaml_overrides import apply_overrides, read_yaml

ActionMode = Literal["torque", "residual"]
ResidualControllerName = Literal["osc", "osc_friction", "osc_observer"]
Sensors = Literal["encoders", "encoders+tracker"]
Activation = Literal["relu", "tanh", "elu", "leaky_relu", "gelu", "silu"]
VecEnvKind = Literal["native", "dummy", "subproc"]
Device = Literal["cpu", "cuda", "auto"]
LearningRateSchedule = Literal["constant", "linear"]

ACTIVATIONS: tuple[str, ...] = get_args(Activation)
POSITIVE = number_rule(0, strict=True)  # "a finite number > 0", the library's wording


def _within(name: str, value: float, minimum: float, maximum: float | None = None) -> None:
    """Refuse ``value`` below ``minimum`` or above ``maximum`` (None: no upper bound), in the library's wording."""
    if value < minimum or (maximum is not None and value > maximum):
        whole = isinstance(value, int) and maximum is None
        fail(name, whole_rule(int(minimum)) if whole else number_rule(minimum, maximum=maximum), value)


def _check_range(
    name: str, value: tuple[float, float] | None, strict: bool = False, bounds: tuple[float, float] | None = None
) -> None:
    if value is not None and not range_holds(value[0], value[1], strict, bounds):
        fail(name, range_rule(strict, bounds), list(value))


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
    config, the name itself, or a plain copy of the mapping (the env's own, to change at will)."""
    if not isinstance(trajectory, Mapping):
        return trajectory
    plain = to_dict(trajectory)
    return path_distribution(plain) if DISTRIBUTION_KEY in plain else plain


@dataclass(frozen=True)
class EnvConfig(Section):
    """``PumaTrack-v0`` keyword arguments (see ``puma_env.env.PumaTrackEnv``).

    ``residual_controller`` names the base controller of residual mode, built with
    ``controllers.make_controller``; it is ignored in torque mode. ``trajectory`` is a preset name
    (``puma_env.trajectories.PRESET_NAMES``), ``"random"`` (a new sampled path every episode: the
    task distribution), ``{"distribution": {...}}`` (the same with some of
    ``puma_env.trajectories.PathDistribution``'s ranges changed, e.g. ``{speed: [0.05, 0.3]}``) or
    a mapping for ``trajectory_from_config``.
    """

    trajectory: str | Mapping[str, Any] = "blended_circles"  # a mapping is stored frozen (``FrozenMapping``)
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
    inertia_scale_range: tuple[float, float] | None = None
    observe_previous_action: bool = False
    observe_error_integral: bool = False
    error_observation_gain: float = 1.0
    sensors: Sensors = "encoders"
    robot_model: str = "seed"  # "seed", "pumasim" or a model file of puma-identify

    def __post_init__(self) -> None:
        _within("frame_skip", self.frame_skip, 1)
        for name in ("friction_scale", "payload", "torque_noise_scale", *SCALE_MAXIMA):  # those with the env's bounds
            _within(name, getattr(self, name), 0.0, SCALE_MAXIMA.get(name))
        if self.max_position_error <= 0:
            fail("max_position_error", number_rule(0, strict=True, unit="m"), self.max_position_error)
        if self.error_observation_gain <= 0:  # non-finite numbers are refused when the config is read
            fail("error_observation_gain", POSITIVE, self.error_observation_gain)
        _check_range("payload_range", self.payload_range)
        _check_range("friction_scale_range", self.friction_scale_range)
        _check_range("inertia_scale_range", self.inertia_scale_range, bounds=INERTIA_SCALE_BOUNDS)
        self._check_robot_model()
        self._check_trajectory()

    def _check_robot_model(self) -> None:
        from puma_env.robot_model import load_robot_model

        try:
            load_robot_model(self.robot_model)
        except (ValueError, OSError) as error:
            raise ValueError(f"robot_model: {error}") from None

    def _check_trajectory(self) -> None:
        from puma_env.trajectories import PRESET_NAMES, trajectory_from_config

        if isinstance(self.trajectory, str):
            if self.trajectory not in (*PRESET_NAMES, RANDOM_TRAJECTORY):
                names = [*PRESET_NAMES, RANDOM_TRAJECTORY]
                fail("trajectory", f"a preset name, one of {names}, or a mapping", self.trajectory)
            return
        # A frozen config holds a mapping that cannot change (so nothing bypasses this check), not
        # the caller's: checked as the plain data the env gets (``env_trajectory``).
        object.__setattr__(self, "trajectory", frozen(self.trajectory))
        plain = to_dict(self.trajectory)
        if DISTRIBUTION_KEY in plain:
            try:
                path_distribution(plain)
            except (ValueError, TypeError) as error:
                raise ValueError(f"trajectory: {error}") from None
            return
        try:
            trajectory_from_config(plain)
        except (ValueError, TypeError, KeyError) as error:
            raise ValueError(f"trajectory: {error}") from None


@dataclass(frozen=True)
class PolicyConfig(Section):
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
            fail("net_arch", "a non-empty list of layer sizes >= 1", list(self.net_arch))


@dataclass(frozen=True)
class SACConfig(Section):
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
            fail("learning_rate", POSITIVE, self.learning_rate)
        _within("buffer_size", self.buffer_size, 1)
        _within("learning_starts", self.learning_starts, 0)
        _within("batch_size", self.batch_size, 1)
        if self.batch_size > self.buffer_size:
            fail("batch_size", f"at most buffer_size = {self.buffer_size}", self.batch_size)
        if not 0.0 < self.tau <= 1.0:
            fail("tau", "a finite number in (0, 1]", self.tau)
        if not 0.0 <= self.gamma < 1.0:
            fail("gamma", "a finite number in [0, 1)", self.gamma)
        _within("train_freq", self.train_freq, 1)
        if self.gradient_steps < 1 and self.gradient_steps != -1:
            fail("gradient_steps", f"{whole_rule(1)} or -1", self.gradient_steps)
        self._check_ent_coef()
        if isinstance(self.target_entropy, str) and self.target_entropy != "auto":
            fail("target_entropy", "a finite number or 'auto'", self.target_entropy)

    def _check_ent_coef(self) -> None:
        expected = f"{POSITIVE}, 'auto' or 'auto_<initial value > 0>'"
        value = self.ent_coef
        if isinstance(value, str):
            if value == "auto":
                return
            initial = value.removeprefix("auto_") if value.startswith("auto_") else None
            try:  # SB3 reads float(value.split("_")[1]): "auto_1_2" would be 1 there and 12 in float()
                ok = initial is not None and "_" not in initial and 0 < float(initial) < float("inf")
            except ValueError:
                ok = False
            if not ok:
                fail("ent_coef", expected, value)
        elif value <= 0:
            fail("ent_coef", expected, value)


@dataclass(frozen=True)
class PPOConfig(Section):
    """SB3 ``PPO`` hyperparameters (defaults: SB3's, but the policy's: ``PolicyConfig``'s 256 x 256
    ReLU networks, where SB3's are 64 x 64 Tanh). ``n_steps`` is the rollout length per env (a
    rollout holds ``n_steps * n_envs`` env steps), cut into minibatches of ``batch_size`` for
    ``n_epochs`` passes; ``gae_lambda`` is GAE's lambda, ``clip_range`` the policy ratio's clip,
    ``ent_coef`` and ``vf_coef`` weigh the entropy bonus and the value loss, ``log_std_init`` is the
    initial log standard deviation of the Gaussian policy (state-independent, as SB3's), and
    ``target_kl`` (null: none) ends a rollout's epochs early once the approximate KL divergence
    passes 1.5 times it. ``learning_rate_schedule`` as in the ``sac`` section.
    """

    learning_rate: float = 3e-4
    learning_rate_schedule: LearningRateSchedule = "constant"
    n_steps: int = 2048
    batch_size: int = 64
    n_epochs: int = 10
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    log_std_init: float = 0.0
    target_kl: float | None = None
    policy_kwargs: PolicyConfig = field(default_factory=PolicyConfig)

    def __post_init__(self) -> None:
        if self.learning_rate <= 0:
            fail("learning_rate", POSITIVE, self.learning_rate)
        _within("n_steps", self.n_steps, 1)
        _within("batch_size", self.batch_size, 2)  # SB3 normalizes advantages over a minibatch
        _within("n_epochs", self.n_epochs, 1)
        if not 0.0 <= self.gamma < 1.0:
            fail("gamma", "a finite number in [0, 1)", self.gamma)
        if not 0.0 <= self.gae_lambda <= 1.0:
            fail("gae_lambda", "a finite number in [0, 1]", self.gae_lambda)
        for name in ("clip_range", "max_grad_norm"):
            if getattr(self, name) <= 0:
                fail(name, POSITIVE, getattr(self, name))
        for name in ("ent_coef", "vf_coef"):
            _within(name, getattr(self, name), 0.0)
        if self.target_kl is not None and self.target_kl <= 0:
            fail("target_kl", f"{POSITIVE} or null", self.target_kl)


@dataclass(frozen=True)
class NormalizeConfig(Section):
    """SB3's ``VecNormalize`` on the training envs (off by default): ``observation`` scales each
    observation entry by its running mean and standard deviation and clips it to
    +-``clip_observation``; ``reward`` scales rewards by the running standard deviation of the
    discounted return (the algorithm's gamma) and clips them to +-``clip_reward``. The statistics are
    saved beside every model (``vecnormalize.pkl``) and ``puma-eval`` applies the observation part."""

    observation: bool = False
    reward: bool = False
    clip_observation: float = 10.0
    clip_reward: float = 10.0

    @property
    def enabled(self) -> bool:
        return self.observation or self.reward

    def __post_init__(self) -> None:
        for name in ("clip_observation", "clip_reward"):
            if getattr(self, name) <= 0:
                fail(name, POSITIVE, getattr(self, name))


@dataclass(frozen=True)
class TrainConfig(Section):
    """A whole ``puma-train`` run. Frequencies count env steps (summed over the ``n_envs`` envs).
    ``algorithm`` picks SB3's SAC or PPO or sb3-contrib's TQC or CrossQ (``train.algorithms``); the
    ``sac`` section holds the hyperparameters the off-policy three share (CrossQ ignores ``tau``: it
    has no target net), the ``ppo`` section PPO's; the other section is not used.
    ``max_minutes`` ends the training early, as a finished run, once that much wall time has passed
    (a budget on a shared machine; ``total_steps`` stays the step budget)."""

    algorithm: AlgorithmName = "sac"
    env: EnvConfig = field(default_factory=EnvConfig)
    sac: SACConfig = field(default_factory=SACConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    normalize: NormalizeConfig = field(default_factory=NormalizeConfig)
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
            fail("max_minutes", f"{POSITIVE} or null", self.max_minutes)
        for name in ("total_steps", "n_envs", "eval_freq", "n_eval_episodes", "checkpoint_freq"):
            _within(name, getattr(self, name), 1)
        check_seed("seed", self.seed)
        if not self.out_dir.strip():
            fail("out_dir", "a non-empty folder name", self.out_dir)
        rollout = self.ppo.n_steps * self.n_envs
        if self.algorithm == "ppo" and self.ppo.batch_size > rollout:
            fail("ppo.batch_size", f"at most ppo.n_steps * n_envs = {rollout} (one rollout)", self.ppo.batch_size)
        if self.algorithm == "ppo" and self.total_steps < rollout:  # SB3's PPO collects whole rollouts
            fail("total_steps", f"at least ppo.n_steps * n_envs = {rollout} with PPO (one rollout)", self.total_steps)


# --- YAML files and overrides ---------------------------------------------------------------------


def load_config(path: str | Path, overrides: Sequence[str] = (), out_dir: str | None = None) -> TrainConfig:
    """Read, override and validate a ``TrainConfig``; ``out_dir`` (``--out``) wins over the file's."""
    data = apply_overrides(read_yaml(path), overrides)
    if out_dir is not None:
        data["out_dir"] = out_dir
    return from_mapping(TrainConfig, data)


def resumed_config(config: TrainConfig, overrides: Sequence[str] = ()) -> TrainConfig:
    """The config ``--resume`` continues: the run folder's own ``config.yaml`` (the interrupted
    run's resolved config, its ``--set`` overrides included) with ``overrides`` (the resume
    command's) on top, in ``config.out_dir``. ``config`` (the command's file) only names the folder,
    and stands in when the folder holds no ``config.yaml``."""
    saved = RunPaths(Path(config.out_dir)).config
    if not saved.is_file():
        return config
    try:
        return load_config(saved, overrides, out_dir=config.out_dir)
    except ValueError as error:  # the command's own file and overrides were valid: name the folder's file
        message = str(error)
        raise ValueError(message if message.startswith(str(saved)) else f"{saved}: {message}") from None


def dump_config(config: TrainConfig) -> str:
    """The resolved config as YAML text that ``load_config`` reads back to an equal config."""
    return yaml.safe_dump(to_dict(config), sort_keys=False)


def reference() -> list[str]:
    """One line per config key: dotted path, type and default (for ``--help``)."""
    return typed_data.reference(TrainConfig)
