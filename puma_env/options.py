"""The env's arguments, validated once: what the single env and the vector env share."""

from __future__ import annotations

import copy
import math
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any, Literal, Protocol

import numpy as np

from puma_env.observation import POSITION_OBS_SCALE
from puma_env.rewards import RewardWeights
from puma_env.robot_model import RobotModelName, load_robot_model
from puma_env.trajectories import JOINT_PRESET_NAMES, PRESET_NAMES, preset, trajectory_from_config
from puma_env.trajectories.base import check_duration, check_finite_samples, check_trajectory_protocol
from puma_env.trajectories.sampler import PathDistribution, PathSampler
from puma_env.validation import check_choice, check_number, check_whole

ActionMode = Literal["torque", "residual"]
ACTION_MODES: tuple[str, ...] = ("torque", "residual")
RANDOM_TRAJECTORY = "random"  # trajectory argument: a new sampled path every reset
Sensors = Literal["encoders", "encoders+tracker"]
SENSORS: tuple[str, ...] = ("encoders", "encoders+tracker")  # what the robot measures (the env's docstring)


class ResidualBase(Protocol):
    """What residual mode needs of a controller (``controllers.OperationalSpaceController`` is one).

    Over a batch of N envs: ``reset(trajectories, env_ids)`` at every (auto)reset and
    ``controller(t, q, dq) -> tau`` with t (N,) [s], q and dq (N, 3), tau (N, 3) [Nm]. The single
    env calls ``reset(trajectory)`` and ``controller(t, q, dq)`` with a float t and (3,) arrays.
    """

    def reset(self, trajectories: Any, env_ids: Any = None) -> None: ...

    def __call__(self, t: Any, q: np.ndarray, dq: np.ndarray) -> np.ndarray: ...


# id(controller) -> the env stepping with it (a weak reference: the entry goes with the env).
_CONTROLLER_OWNERS: dict[int, weakref.ref] = {}


def own_controller(controller: ResidualBase | None, owner: object) -> ResidualBase | None:
    """``controller`` for the env ``owner``, or a deep copy of it when another live env already
    steps with it: a controller holds its episode's path (and an observer its estimate), which two
    envs must not share, and ``gym.make_vec``'s "sync" mode and SB3's ``DummyVecEnv`` hand every env
    the same keyword arguments."""
    if controller is None:
        return None
    holder = _CONTROLLER_OWNERS.get(id(controller))
    if holder is not None and holder() not in (None, owner):
        controller = copy.deepcopy(controller)
    key = id(controller)

    def release(ref: weakref.ref) -> None:
        if _CONTROLLER_OWNERS.get(key) is ref:
            del _CONTROLLER_OWNERS[key]

    _CONTROLLER_OWNERS[key] = weakref.ref(owner, release)
    return controller


def range_rule(strict: bool = False, bounds: tuple[float, float] | None = None) -> str:
    """What a (low, high) range must be, as the messages say it (the training config's too); with
    ``bounds`` (the least low, the largest high) both ends within them."""
    if bounds is not None:
        return f"a pair {bounds[0]:g} <= low <= high <= {bounds[1]:g} of finite numbers"
    return f"a pair {'0 < low' if strict else '0 <= low'} <= high of finite numbers"


def range_holds(lo: float, hi: float, strict: bool = False, bounds: tuple[float, float] | None = None) -> bool:
    """Whether (lo, hi) follows ``range_rule(strict, bounds)``."""
    within = bounds is None or (bounds[0] <= lo and hi <= bounds[1])
    return math.isfinite(lo) and math.isfinite(hi) and (lo > 0 if strict else lo >= 0) and lo <= hi and within


# [1] the links' and motors' inertia a plant may be drawn with, a tenth to ten times the PUMA's (the
# shipped configs draw 0.8-1.3): a lighter or heavier arm is no PUMA 560, and at 1e-30 MuJoCo finds
# the mass matrix singular, at 1e300 the torques overflow, each episode ending "unstable" at step 0.
INERTIA_SCALE_BOUNDS = (0.1, 10.0)


def check_range(
    name: str, value: tuple[float, float] | None, strict: bool = False, bounds: tuple[float, float] | None = None
) -> tuple[float, float] | None:
    """A (low, high) range with 0 <= low <= high (0 < low when ``strict``; within ``bounds`` when
    given), as floats; None passes. Each end is a number as the single value is (``check_number``:
    no bool, no string), and the range a list, tuple or array of two (a string is none)."""
    if value is None:
        return None
    pair = list(value) if isinstance(value, (list, tuple, np.ndarray)) else []
    if len(pair) != 2:
        raise ValueError(f"{name} must be a pair (low, high), got {value!r}")
    try:
        lo, hi = (check_number(name, v) for v in pair)
    except ValueError:
        lo = hi = math.nan  # a bool, a string or no number: refused below
    if not range_holds(lo, hi, strict, bounds):
        raise ValueError(f"{name} must be {range_rule(strict, bounds)}, got {value!r}")
    return lo, hi


def check_scalar(
    name: str, value: float, minimum: float = 0.0, strict: bool = False, maximum: float | None = None
) -> float:
    return check_number(name, value, minimum, strict=strict, maximum=maximum)


# The largest scales the env takes (the env's docstring table): each where the noise or the residual
# stops meaning anything more, long before float64 overflows (an observation noise of 1e308 made inf
# observations, a reset noise of 1e308 NumPy's OverflowError at reset, a residual scale of 1e307 NaN
# torques, 0 x inf).
SCALE_MAXIMA: dict[str, float] = {
    # A std of 1 m on the observed tip position (5 per m): the arm's whole reach (L1 + L2 + L3: 1.00 m,
    # 1.03 m on pumasim); it is also the clip (+-5, ERROR_OBS_CLIP) of the observed errors, their whole range.
    "observation_noise_scale": POSITION_OBS_SCALE * 1.0,
    # [rad, rad/s] U(-pi, pi) on a joint angle already reaches every angle of a turn.
    "reset_noise_scale": math.pi,
    # The residual then reaches every torque in [-limit, limit] from any base torque within the limits.
    "residual_scale": 2.0,
    # A std of the whole limit: the noise's 2 sigma (2 limits, the residual's 2) already reaches every
    # torque within the limits from any command within them, and the clip makes a larger noise a coin
    # flip between -limit and +limit (1e10 was accepted). Checked per env (``puma_env.plants.EnvPlant``).
    "torque_noise_scale": 1.0,
}


FRAME_SKIP = 10  # the env's default: physics steps per env step when neither argument is given
# [s] the longest control step: a controller slower than 1 Hz tracks nothing of a path of seconds,
# and each step's physics is allocated at once (a step of hours would ask for gigabytes).
MAX_CONTROL_DT = 1.0


def resolve_frame_skip(frame_skip: int | None, control_dt: float | None, physics_dt: float) -> int:
    """Physics steps per env step: ``frame_skip``, or the steps of ``control_dt`` [s], or
    ``FRAME_SKIP`` when neither is given (None). Given both, they must agree, whatever value
    ``frame_skip`` has (the default's value too). A control step is at most ``MAX_CONTROL_DT``."""
    most = math.floor(MAX_CONTROL_DT / physics_dt + 1e-9)
    skip = FRAME_SKIP if frame_skip is None else check_whole("frame_skip", frame_skip)
    if skip > most:
        raise ValueError(
            f"frame_skip must be a whole number in [1, {most}] (a control step of at most {MAX_CONTROL_DT:g} s "
            f"of {physics_dt:g} s physics steps), got {frame_skip!r}"
        )
    if control_dt is not None:
        control_dt = check_scalar("control_dt", control_dt, strict=True)
        if control_dt > MAX_CONTROL_DT:
            raise ValueError(f"control_dt must be a finite number in (0, {MAX_CONTROL_DT:g}] [s], got {control_dt!r}")
        steps = round(control_dt / physics_dt)
        # Within a relative 1e-6 of the multiple: NumPy's float32 0.01 is 0.009999999776 (2e-8 off).
        if steps < 1 or abs(control_dt - steps * physics_dt) > 1e-6 * control_dt:
            raise ValueError(
                f"control_dt must be a whole multiple of the physics step {physics_dt} s, got {control_dt!r}"
            )
        if frame_skip is not None and skip != steps:
            raise ValueError(
                f"frame_skip={skip} and control_dt={control_dt:g} s disagree ({control_dt:g} s is {steps} "
                f"physics steps of {physics_dt:g} s); give one of them"
            )
        return steps
    return skip


# What the env's ``trajectory`` takes, as its messages say it (``preset`` alone also knows the joint presets).
TRAJECTORY_RULE = (
    f"a task-space preset ({', '.join(PRESET_NAMES)}), {RANDOM_TRAJECTORY!r}, a PathDistribution, a config "
    "mapping or a trajectory object"
)


def make_trajectory(trajectory: str | Mapping[str, Any] | Any) -> Any:
    """A preset name, a config mapping or a trajectory object -> a task-space trajectory object."""
    if isinstance(trajectory, str) and trajectory in PRESET_NAMES + JOINT_PRESET_NAMES:
        out = preset(trajectory)
    elif isinstance(trajectory, Mapping):
        out = trajectory_from_config(trajectory, check=False)  # checked on the plant by the env
    elif hasattr(trajectory, "sample") and hasattr(trajectory, "duration"):
        out = trajectory
    else:
        raise ValueError(f"trajectory must be {TRAJECTORY_RULE}, got {trajectory!r}")
    check_trajectory(out)
    return out


def check_trajectory(trajectory: Any) -> None:
    """A trajectory as the env uses it: its space "task", its duration in (0, ``MAX_DURATION``] and
    ``sample(t)`` three finite (len(t), 3) arrays at a few times ((3,) each for a float t); a user's
    object that fails any of these would fail far from its cause (a NaN observation, an IndexError)."""
    check_trajectory_protocol(trajectory, ("task",), "PumaTrack-v0")  # as the controllers check it
    duration = check_duration(trajectory)
    times = np.linspace(0.0, duration, 5)
    for t, shape, what in ((times, (5, 3), "5 times t"), (duration / 2, (3,), "a float t")):
        try:
            given = trajectory.sample(t)
        except Exception as error:  # the object's own, of any kind: it names neither the env nor the call
            called = f"an array of {what}" if np.ndim(t) else f"t={t!r}"
            raised = " ".join(f"{type(error).__name__}: {error}".split())
            raise ValueError(
                f"the env calls trajectory.sample(t) with a float t and with arrays of times t; with {called} "
                f"it raised {raised}"
            ) from error
        try:
            samples = tuple(np.asarray(s, dtype=np.float64) for s in given)
        except (TypeError, ValueError):  # not arrays of numbers
            samples = ()
        if len(samples) != 3:
            raise ValueError(f"trajectory.sample(t) must return three arrays of numbers (p, dp, ddp), got {given!r}")
        if any(s.shape != shape for s in samples):
            raise ValueError(
                f"trajectory.sample(t) must return (p, dp, ddp), each of shape {shape} for {what}, "
                f"got shapes {[s.shape for s in samples]}"
            )
        check_finite_samples(tuple(s.reshape(-1, 3) for s in samples), np.atleast_1d(t))  # type: ignore[arg-type]


def is_sampled(trajectory: Any) -> bool:
    """A task drawn anew every episode: ``"random"`` or a ``PathDistribution``."""
    return isinstance(trajectory, PathDistribution) or (isinstance(trajectory, str) and trajectory == RANDOM_TRAJECTORY)


def make_task(trajectory: Any, model: Any) -> Any:
    """A trajectory object, or for a sampled task a ``PathSampler`` of feasible paths on ``model``."""
    if is_sampled(trajectory):
        return PathSampler(model, trajectory if isinstance(trajectory, PathDistribution) else None)
    return make_trajectory(trajectory)


def make_tasks(trajectory: Any, num_envs: int, models: Sequence[Any]) -> list[Any]:
    """One task per env (``make_task`` on env i's plant ``models[i]``): a single spec shared by all
    (one task object per distinct plant), or a sequence (list or tuple) of ``num_envs`` specs."""
    if isinstance(trajectory, (list, tuple)):
        if len(trajectory) != num_envs:
            raise ValueError(f"trajectory: got a sequence of {len(trajectory)} for num_envs={num_envs}")
        return [make_task(t, model) for t, model in zip(trajectory, models, strict=True)]
    if not is_sampled(trajectory):
        return [make_task(trajectory, models[0])] * num_envs
    shared = {id(model): model for model in models}
    samplers = {key: make_task(trajectory, model) for key, model in shared.items()}
    return [samplers[id(model)] for model in models]


@dataclass(frozen=True)
class EnvOptions:
    """The validated task arguments of ``PumaTrack-v0`` that every env of a batch shares (see its
    docstring table); each env's plant is a ``puma_env.plants.EnvPlant``. Made by ``env_options``
    from an env's arguments: their defaults are the env's signature's, not repeated here."""

    observation_noise_scale: float
    reward_weights: RewardWeights  # given as a RewardWeights, a mapping or None (the defaults)
    reset_noise_scale: float
    max_position_error: float
    action_mode: ActionMode
    residual_controller: ResidualBase | None
    residual_scale: float
    payload_range: tuple[float, float] | None
    friction_scale_range: tuple[float, float] | None
    inertia_scale_range: tuple[float, float] | None
    observe_previous_action: bool
    observe_error_integral: bool
    error_observation_gain: float
    sensors: Sensors
    robot_model: RobotModelName

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        check_choice("sensors", self.sensors, SENSORS)
        load_robot_model(self.robot_model)  # a clear error for a bad name or file now
        for name, maximum in SCALE_MAXIMA.items():
            if name != "torque_noise_scale":  # a plant's (each env may have its own)
                set_(self, name, check_scalar(name, getattr(self, name), maximum=maximum))
        for name in ("max_position_error", "error_observation_gain"):
            set_(self, name, check_scalar(name, getattr(self, name), strict=True))
        set_(self, "payload_range", check_range("payload_range", self.payload_range))
        set_(self, "friction_scale_range", check_range("friction_scale_range", self.friction_scale_range))
        inertia = check_range("inertia_scale_range", self.inertia_scale_range, bounds=INERTIA_SCALE_BOUNDS)
        set_(self, "inertia_scale_range", inertia)
        weights = self.reward_weights
        if weights is None:
            weights = RewardWeights()
        elif isinstance(weights, Mapping):
            weights = RewardWeights.from_mapping(weights)
        elif not isinstance(weights, RewardWeights):
            raise ValueError(f"reward_weights must be a RewardWeights, a mapping or None, got {weights!r}")
        set_(self, "reward_weights", weights)
        for name in ("observe_previous_action", "observe_error_integral"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):  # NumPy's too, as a Python bool
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
            set_(self, name, bool(getattr(self, name)))
        check_choice("action_mode", self.action_mode, ACTION_MODES)
        if self.action_mode == "residual" and self.residual_controller is None:
            raise ValueError(
                "action_mode='residual' needs residual_controller, e.g. controllers.OperationalSpaceController()"
            )
        base = self.residual_controller
        if base is not None and not (callable(base) and callable(getattr(base, "reset", None))):
            raise ValueError(
                "residual_controller must have reset(trajectories, env_ids=None) and be called as "
                f"controller(t, q, dq) -> tau (puma_env.options.ResidualBase), got {base!r}"
            )
        if self.action_mode != "residual" and self.residual_controller is not None:
            raise ValueError(
                f"residual_controller is used only with action_mode='residual', got action_mode={self.action_mode!r}"
            )

    @property
    def tracker(self) -> bool:
        """True when an external tracker measures the tip (the observation's pose entries are the true tip's)."""
        return self.sensors == "encoders+tracker"

    @property
    def randomized(self) -> bool:
        """True when each episode draws its own plant (each env then needs its own model)."""
        ranges = (self.payload_range, self.friction_scale_range, self.inertia_scale_range)
        return any(r is not None for r in ranges)


def env_options(arguments: Mapping[str, Any], owner: object) -> EnvOptions:
    """The ``EnvOptions`` of an env's arguments (``locals()`` of its ``__init__``, whose signature
    holds the defaults: the single env's and the vector env's, kept equal by a test), the residual
    controller the one ``owner`` steps with (``own_controller``)."""
    values = {field.name: arguments[field.name] for field in fields(EnvOptions)}
    values["residual_controller"] = own_controller(values["residual_controller"], owner)
    return EnvOptions(**values)
