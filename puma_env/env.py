"""``PumaTrack-v0``: a torque-controlled planar PUMA tracking an operational-space trajectory."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar, Literal, Protocol

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from puma_env import kinematics
from puma_env.model import (
    TARGET_BODY,
    TIP_SITE,
    PlantName,
    as_plant,
    joint_offsets,
    link_lengths,
    load_model,
    nominal_friction,
    set_friction,
    set_payload,
    torque_limits,
)
from puma_env.rendering import CheckedRenderer, check_render_mode
from puma_env.rewards import RewardWeights, reward_terms
from puma_env.trajectories import check_feasible, preset, trajectory_from_config
from puma_env.trajectories.sampler import PathDistribution, PathSampler

ActionMode = Literal["torque", "residual"]
ACTION_MODES: tuple[str, ...] = ("torque", "residual")

# Observation scales: each entry of order one along the lab's tasks (the scaling that let SAC
# learn in the prototype, see shared/reference/measurements.md).
OBS_ORIGIN = (0.6, 0.35)  # m, the lab's circle centre: task positions are observed relative to it
POSITION_OBS_SCALE = 5.0  # 1/m
JOINT_VELOCITY_OBS_SCALE = 0.3  # s/rad
TASK_VELOCITY_OBS_SCALE = 2.0  # s/m
TASK_ACCELERATION_OBS_SCALE = 0.5  # s^2/m
POSITION_ERROR_OBS_SCALE = 50.0  # 1/m, clipped to +-ERROR_OBS_CLIP
VELOCITY_ERROR_OBS_SCALE = 5.0  # s/m, clipped to +-ERROR_OBS_CLIP
ERROR_OBS_CLIP = 5.0
OBS_SIZE = 31
PREVIOUS_ACTION_OBS_SIZE = OBS_SIZE + 3  # with observe_previous_action=True
RANDOM_TRAJECTORY = "random"  # trajectory argument: a new sampled path every reset

_UNSTABLE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
)
_isfinite = math.isfinite
_FLOAT64 = np.dtype(np.float64)


def _is_pure(trajectory: Any) -> bool:
    """True for the trajectories of ``puma_env.trajectories``: frozen dataclasses whose ``sample`` is
    a function of t alone (a user's object may keep state, so its samples are never memoized)."""
    cls = type(trajectory)
    params = getattr(cls, "__dataclass_params__", None)
    return bool(params is not None and params.frozen and cls.__module__.startswith("puma_env.trajectories."))


def _idle_stages(model: mujoco.MjModel) -> int:
    """MuJoCo disable flags for pipeline stages that cannot change a number of this model, each
    about 10 % of an ``mj_step`` of the plant (benchmarks/RESULTS.md):

    * contacts, when no geom pair can collide (no explicit pairs, no flexes, and every contype or
      every conaffinity 0, as in the plant): collision detection always finds nothing;
    * constraint islands, when the model is a single kinematic tree: every constraint then acts on
      that one tree, the only possible island is the whole problem, and discovering it is pure cost.
    """
    flags = 0
    if not (model.npair or model.nflex) and (not model.geom_contype.any() or not model.geom_conaffinity.any()):
        flags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    if model.ntree == 1:
        flags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    return int(flags)


class ResidualBase(Protocol):
    """What residual mode needs of a controller (``controllers.OperationalSpaceController`` is one)."""

    def reset(self, trajectory: Any) -> None: ...

    def __call__(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray: ...


def _check_range(name: str, value: tuple[float, float] | None) -> tuple[float, float] | None:
    if value is None:
        return None
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (low, high), got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
        raise ValueError(f"{name} must be a pair 0 <= low <= high of finite numbers, got {value!r}")
    return lo, hi


def _check_scalar(name: str, value: float, minimum: float = 0.0, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value < minimum or (strict and value == minimum):
        bound = ">" if strict else ">="
        raise ValueError(f"{name} must be a finite number {bound} {minimum}, got {value!r}")
    return value


class PumaTrackEnv(gym.Env):
    """A torque-controlled planar PUMA 560 tracking an operational-space trajectory.

    The plant is ``puma_env.model.load_model(plant=plant)`` (1 ms physics); one env step holds the torque for
    ``frame_skip`` physics steps. The task frame is x forward, y up, alpha = q1 + q2 + q3.

    ## Action space

    ``Box(-1, 1, (3,), float32)``: joint torques as fractions of the model's torque limits
    (``actuator_ctrlrange``: 156.4, 89.4, 20.1 Nm). Finite values outside [-1, 1] are clipped and
    counted (``info["clipped_actions"]``); a non-finite action or a wrong shape raises
    ``ValueError`` and leaves the state untouched. With ``action_mode="residual"`` the applied torque
    is ``residual_controller(t, q, dq) + action * residual_scale * limits``, clipped to the limits.

    ## Observation space

    ``Box(-inf, inf, (31,), float64)``, always finite; ``(34,)`` with ``observe_previous_action=True``:

    | index | observation | scale |
    |-------|-------------|-------|
    | 0-2   | sin(q1), sin(q2), sin(q3) | 1 |
    | 3-5   | cos(q1), cos(q2), cos(q3) | 1 |
    | 6-8   | joint velocities dq [rad/s] | 0.3 |
    | 9-11  | tip pose: x - 0.6, y - 0.35 [m], alpha [rad] | 5, 5, 1 |
    | 12-14 | tip velocity dx, dy [m/s], dalpha [rad/s] | 2 |
    | 15-17 | desired pose: x_d - 0.6, y_d - 0.35 [m], alpha_d [rad] | 5, 5, 1 |
    | 18-20 | desired velocity [m/s, rad/s] | 2 |
    | 21-23 | desired acceleration [m/s², rad/s²] | 0.5 |
    | 24-26 | pose error x - x_d, y - y_d [m], alpha - alpha_d [rad] | 50, 50, 50, clipped to ±5 |
    | 27-29 | velocity error [m/s, rad/s] | 5, clipped to ±5 |
    | 30    | time left, 1 - t / duration | 1 |
    | 31-33 | previous action (only with observe_previous_action=True) | 1 |

    ## Rewards

    ``reward = reward_position + reward_orientation + reward_effort + reward_smoothness``
    (``puma_env.rewards``; a the clipped action, a_prev the previous step's, zero after a reset):

    | term | formula | default weights |
    |------|---------|-----------------|
    | reward_position | position (1 - tanh(abs(e_xy) / position_scale)) | 1.0, 0.05 m |
    | reward_orientation | orientation (1 - tanh(abs(e_alpha) / orientation_scale)) | 1.0, 0.3125 rad |
    | reward_effort | -effort sum(a²) | 0.001 |
    | reward_smoothness | -smoothness sum((a - a_prev)²) | 1.0 |

    The terms are in ``info``. Each step the reward lies in ``RewardWeights().bounds`` ([-12.003, 2]).

    ## Starting state

    The trajectory's first point by inverse kinematics on the lab's elbow-down branch, at rest,
    with q and dq perturbed by ``U(-reset_noise_scale, reset_noise_scale)``.

    ## Episode end

    Truncation at the trajectory's end (2000 steps for ``blended_circles`` at 100 Hz; each sampled
    path's own duration with ``trajectory="random"``). Termination
    when the position error exceeds ``max_position_error`` or the simulation becomes unstable
    (a MuJoCo bad-qacc/qvel/qpos warning); ``info["termination_reason"]`` says which
    (``"position_error"``, ``"unstable"``). A NaN never leaves the env.

    ## Info

    ``time`` [s], ``q``, ``dq``, ``x``, ``x_desired`` (x, y, alpha), ``position_error`` [m],
    ``orientation_error`` [rad], ``torque`` [Nm applied], ``saturated`` (bool per joint: the
    commanded torque reached the limit), ``clipped_actions``, ``reward_position``,
    ``reward_orientation``, ``reward_effort``, ``reward_smoothness``, ``payload`` [kg],
    ``friction_scale``, ``termination_reason``.

    ## Tasks

    ``trajectory="random"`` draws a new feasible path at every ``reset`` from the env's seeded RNG
    (``puma_env.trajectories.sampler``: circles, blended circles, polylines of 3-6 points and words,
    5-20 s, tool angle in [-0.5, 0.5] rad); a ``PathDistribution`` instead of "random" draws from
    its own ranges. ``env.unwrapped.trajectory`` is the episode's path. Before the first reset it
    is a fixed draw.

    ## Arguments

    | argument | default | meaning |
    |----------|---------|---------|
    | trajectory | 'blended_circles' | preset name, 'random', PathDistribution, config mapping or trajectory object |
    | frame_skip | 10 | physics steps (1 ms) per env step |
    | control_dt | None | control step [s] instead of frame_skip; a whole multiple of 1 ms |
    | friction_scale | 1.0 | plant friction relative to nominal (0 = off) |
    | payload | 0.0 | point mass at the tool tip [kg] |
    | torque_noise_scale | 0.0 | std of Gaussian torque noise, fraction of each limit |
    | observation_noise_scale | 0.0 | std of Gaussian noise on the scaled observation |
    | reward_weights | None | RewardWeights or mapping; None = defaults |
    | reset_noise_scale | 0.001 | half-width of the uniform start perturbation [rad, rad/s] |
    | max_position_error | 0.3 | termination bound on the position error [m] |
    | action_mode | 'torque' | "torque" or "residual" |
    | residual_controller | None | base controller for residual mode |
    | residual_scale | 0.1 | residual action range, fraction of the limits |
    | payload_range | None | (low, high) kg drawn per episode, overrides payload |
    | friction_scale_range | None | (low, high) drawn per episode, overrides friction_scale |
    | observe_previous_action | False | append the previous clipped action to the observation |
    | render_mode | None | None, "human" or "rgb_array" |
    | width | 640 | render width [px] |
    | height | 480 | render height [px] |
    | plant | 'default' | "default" (seed chain) or "pumasim" (the course simulator), ``puma_env.model.Plant`` |
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 100}

    def __init__(
        self,
        trajectory: str | Mapping[str, Any] | Any = "blended_circles",
        frame_skip: int = 10,
        control_dt: float | None = None,
        friction_scale: float = 1.0,
        payload: float = 0.0,
        torque_noise_scale: float = 0.0,
        observation_noise_scale: float = 0.0,
        reward_weights: RewardWeights | Mapping[str, float] | None = None,
        reset_noise_scale: float = 1e-3,
        max_position_error: float = 0.3,
        action_mode: ActionMode = "torque",
        residual_controller: ResidualBase | None = None,
        residual_scale: float = 0.1,
        payload_range: tuple[float, float] | None = None,
        friction_scale_range: tuple[float, float] | None = None,
        observe_previous_action: bool = False,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        plant: PlantName = "default",
    ) -> None:
        self.plant = as_plant(plant)
        # A sampled task (``trajectory="random"`` or a PathDistribution) starts from a fixed path
        # drawn below; every reset draws a new one from the env's RNG.
        self._sampler: PathSampler | None = None
        sampled = trajectory == RANDOM_TRAJECTORY or isinstance(trajectory, PathDistribution)
        self.trajectory = preset("blended_circles") if sampled else self._make_trajectory(trajectory)
        if self.trajectory.space != "task":
            raise ValueError(f"PumaTrack-v0 tracks task-space trajectories, got a {self.trajectory.space!r} one")
        self.friction_scale = _check_scalar("friction_scale", friction_scale)
        self.payload = _check_scalar("payload", payload)
        self.torque_noise_scale = _check_scalar("torque_noise_scale", torque_noise_scale)
        self.observation_noise_scale = _check_scalar("observation_noise_scale", observation_noise_scale)
        self.reset_noise_scale = _check_scalar("reset_noise_scale", reset_noise_scale)
        self.max_position_error = _check_scalar("max_position_error", max_position_error, strict=True)
        self.residual_scale = _check_scalar("residual_scale", residual_scale)
        self.payload_range = _check_range("payload_range", payload_range)
        self.friction_scale_range = _check_range("friction_scale_range", friction_scale_range)
        if isinstance(reward_weights, RewardWeights):
            self.reward_weights = reward_weights
        elif reward_weights is None:
            self.reward_weights = RewardWeights()
        elif isinstance(reward_weights, Mapping):
            self.reward_weights = RewardWeights.from_mapping(reward_weights)
        else:
            raise ValueError(f"reward_weights must be a RewardWeights, a mapping or None, got {reward_weights!r}")
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {list(ACTION_MODES)}, got {action_mode!r}")
        if action_mode == "residual" and residual_controller is None:
            raise ValueError(
                "action_mode='residual' needs residual_controller, e.g. controllers.OperationalSpaceController()"
            )
        self.action_mode: ActionMode = action_mode
        self.residual_controller = residual_controller
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        check_render_mode(render_mode)  # no display or GL backend: a clear error now, not a crash later
        self.render_mode = render_mode
        if not isinstance(observe_previous_action, bool):
            raise ValueError(f"observe_previous_action must be True or False, got {observe_previous_action!r}")
        self.observe_previous_action = observe_previous_action

        path = None
        if render_mode is not None and not sampled:
            times = np.linspace(0.0, self.trajectory.duration, 240)
            path = self.trajectory.sample(times)[0][:, :2]
        self.model = load_model(
            friction_scale=self.friction_scale, payload=self.payload, path_points=path, plant=self.plant
        )
        self.model.opt.disableflags |= _idle_stages(self.model)
        self.data = mujoco.MjData(self.model)
        # Views into the data (each attribute access builds a new view, ~0.3 us); data is never replaced.
        self._qpos, self._qvel, self._ctrl = self.data.qpos, self.data.qvel, self.data.ctrl
        physics_dt = self.model.opt.timestep
        self.frame_skip = self._frame_skip(frame_skip, control_dt, physics_dt)
        self.dt = self.frame_skip * physics_dt
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.dt)}
        if sampled:
            dist = trajectory if isinstance(trajectory, PathDistribution) else None
            self._sampler = PathSampler(self.model, dist)
            self.trajectory = self._sampler(np.random.default_rng(0))
        check_feasible(self.trajectory, self.model).raise_if_infeasible()

        self.torque_limits = torque_limits(self.model)
        self._lengths = link_lengths(self.model)
        self._nominal_friction = nominal_friction(load_model(plant=self.plant))
        # The tip is forward(q + offsets, lengths): the pumasim plant's forearm offset turns the elbow.
        self._joint_offsets = joint_offsets(self.model)
        self._elbow_offset = float(self._joint_offsets[1])
        self._max_steps = round(self.trajectory.duration / self.dt)
        self._residual_limits = self.residual_scale * self.torque_limits
        self._target_mocap = self.model.body(TARGET_BODY).mocapid[0]
        self._tip_site = self.model.site(TIP_SITE).id
        # Hot-path constants: Python floats (cheaper than numpy on 3-vectors) and a live view of
        # the bad-qpos/qvel/qacc warning counters (reading the three structs costs ~8 us).
        self._residual_limit_values = tuple(self._residual_limits.tolist())
        self._lengths_values = tuple(float(v) for v in self._lengths)
        indices = sorted(int(w) for w in _UNSTABLE_WARNINGS)
        if indices != list(range(indices[0], indices[0] + len(indices))):
            raise RuntimeError(f"MuJoCo's unstable-state warnings are not contiguous: {indices}")
        self._warning_numbers = self.data.warning.number[indices[0] : indices[-1] + 1]

        self.action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        obs_size = PREVIOUS_ACTION_OBS_SIZE if observe_previous_action else OBS_SIZE
        self.observation_space = spaces.Box(-np.inf, np.inf, (obs_size,), np.float64)
        self._renderer = None
        self._width, self._height = int(width), int(height)
        self._steps = 0
        self._episode_payload = self.payload
        self._episode_friction = self.friction_scale
        self._last_obs = np.zeros(obs_size)
        self._previous_action = (0.0, 0.0, 0.0)  # the clipped action of the last step
        self._last_info: dict[str, Any] = {}
        self._desired_memo: tuple[Any, dict[float, tuple[float, ...]] | None] | None = None  # see _desired
        self._start: tuple[bytes, np.ndarray] | None = None  # (x0, its IK), see _start_configuration

    # --- construction helpers -----------------------------------------------------------------

    @staticmethod
    def _make_trajectory(trajectory: str | Mapping[str, Any] | Any) -> Any:
        if isinstance(trajectory, str):
            return preset(trajectory)
        if isinstance(trajectory, Mapping):
            return trajectory_from_config(trajectory, check=False)  # checked on the plant below
        if hasattr(trajectory, "sample") and hasattr(trajectory, "duration"):
            return trajectory
        raise ValueError(
            f"trajectory must be a preset name, a config mapping or a trajectory object, got {trajectory!r}"
        )

    @staticmethod
    def _frame_skip(frame_skip: int, control_dt: float | None, physics_dt: float) -> int:
        if control_dt is not None:
            control_dt = _check_scalar("control_dt", control_dt, strict=True)
            ratio = control_dt / physics_dt
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise ValueError(
                    f"control_dt must be a whole multiple of the physics step {physics_dt} s, got {control_dt!r}"
                )
            return round(ratio)
        if isinstance(frame_skip, bool) or not isinstance(frame_skip, (int, np.integer)) or frame_skip < 1:
            raise ValueError(f"frame_skip must be a whole number >= 1, got {frame_skip!r}")
        return int(frame_skip)

    # --- Gymnasium API ------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        m, d = self.model, self.data
        if self._sampler is not None:
            self.trajectory = self._sampler(rng)
            self._max_steps = round(self.trajectory.duration / self.dt)
        self._episode_payload = self.payload
        if self.payload_range is not None:
            self._episode_payload = float(rng.uniform(*self.payload_range))
            set_payload(m, self._episode_payload)
        self._episode_friction = self.friction_scale
        if self.friction_scale_range is not None:
            self._episode_friction = float(rng.uniform(*self.friction_scale_range))
            viscous, coulomb = self._nominal_friction
            set_friction(m, viscous * self._episode_friction, coulomb * self._episode_friction)

        mujoco.mj_resetData(m, d)
        q0 = self._start_configuration(self.trajectory.sample(0.0)[0])
        noise = self.reset_noise_scale
        perturbation = rng.uniform(-noise, noise, 6)  # the same stream as two draws of 3: q, then dq
        self._qpos[:] = q0 + perturbation[:3]
        self._qvel[:] = perturbation[3:]
        mujoco.mj_forward(m, d)
        self._warnings = self._warning_count()
        self._steps = 0
        self._episode_clipped = 0
        self._previous_action = (0.0, 0.0, 0.0)
        if self.residual_controller is not None:
            self.residual_controller.reset(self.trajectory)
        obs, info, _ = self._observe(0.0, 0.0, 0.0, np.zeros(3), np.zeros(3, dtype=bool), 0)
        info["termination_reason"] = None
        self._last_info = info
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _start_configuration(self, x0: np.ndarray) -> np.ndarray:
        """The inverse kinematics of the start pose x0, cached: it is the same every episode and
        costs about half of a reset. A changed x0 (e.g. a new trajectory) recomputes it."""
        key = np.asarray(x0, dtype=float).tobytes()  # exact: -0.0 and 0.0 differ
        if self._start is None or self._start[0] != key:
            chain = kinematics.inverse(x0, elbow="down", lengths=self._lengths)
            self._start = (key, chain - self._joint_offsets)
        return self._start[1]

    def step(self, action):
        # The per-step path works on Python floats: numpy calls on 3-vectors cost more than the
        # arithmetic. Each operation is the one numpy did elementwise, so every number is the same.
        if action.__class__ is np.ndarray and action.shape == (3,) and action.dtype.char in "fd":
            a0, a1, a2 = action.tolist()  # float32/64 -> Python floats, exact (no float64 copy needed)
        else:
            a = np.asarray(action, dtype=np.float64)
            if a.shape != (3,):
                raise ValueError(f"action must have shape (3,), got shape {a.shape}")
            a0, a1, a2 = a.tolist()
        if not (_isfinite(a0) and _isfinite(a1) and _isfinite(a2)):
            raise ValueError(f"action must be finite, got {[a0, a1, a2]}")
        c0 = 1.0 if a0 > 1.0 else -1.0 if a0 < -1.0 else a0
        c1 = 1.0 if a1 > 1.0 else -1.0 if a1 < -1.0 else a1
        c2 = 1.0 if a2 > 1.0 else -1.0 if a2 < -1.0 else a2
        n_clipped = (c0 != a0) + (c1 != a1) + (c2 != a2)
        self._episode_clipped += n_clipped
        lim0, lim1, lim2 = self.torque_limits.tolist()
        if self.action_mode == "residual":
            base = np.asarray(
                self.residual_controller(float(self.data.time), self._qpos.copy(), self._qvel.copy()), dtype=np.float64
            )
            if base.shape != (3,):
                raise ValueError(f"residual_controller must return 3 joint torques [Nm], got shape {base.shape}")
            b0, b1, b2 = base.tolist()
            r0, r1, r2 = self._residual_limit_values
            u0, u1, u2 = b0 + c0 * r0, b1 + c1 * r1, b2 + c2 * r2
        else:
            u0, u1, u2 = c0 * lim0, c1 * lim1, c2 * lim2
        if self.torque_noise_scale > 0.0:
            n0, n1, n2 = self.np_random.normal(0.0, self.torque_noise_scale, 3).tolist()
            u0, u1, u2 = u0 + n0 * lim0, u1 + n1 * lim1, u2 + n2 * lim2
        saturated = np.array((abs(u0) >= lim0, abs(u1) >= lim1, abs(u2) >= lim2))
        ctrl = self._ctrl
        ctrl[0] = lim0 if u0 > lim0 else -lim0 if u0 < -lim0 else u0
        ctrl[1] = lim1 if u1 > lim1 else -lim1 if u1 < -lim1 else u1
        ctrl[2] = lim2 if u2 > lim2 else -lim2 if u2 < -lim2 else u2
        torque = ctrl.copy()  # MuJoCo reads ctrl but never writes it
        mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
        self._steps += 1

        q = self._qpos.tolist()
        w = self._qvel.tolist()
        if self._warning_count() != self._warnings or not (
            _isfinite(q[0]) and _isfinite(q[1]) and _isfinite(q[2])
            and _isfinite(w[0]) and _isfinite(w[1]) and _isfinite(w[2])
        ):  # fmt: skip
            # MuJoCo has reset or corrupted the state: end the episode on the last finite observation.
            info = dict(self._last_info)
            info.update(termination_reason="unstable", torque=torque, saturated=saturated)
            return np.array(self._last_obs), 0.0, True, False, info

        obs, info, reward = self._observe(c0, c1, c2, torque, saturated, n_clipped, q, w)
        terminated = info["position_error"] > self.max_position_error
        info["termination_reason"] = "position_error" if terminated else None
        truncated = self._steps >= self._max_steps and not terminated
        self._last_info = info
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    # --- observation, reward, info ------------------------------------------------------------

    def _desired(self, t: float) -> tuple[float, ...]:
        """(x_d, y_d, alpha_d, dx_d, dy_d, dalpha_d, ddx_d, ddy_d, ddalpha_d) at t, as floats.

        The control instants are the same every episode (MuJoCo accumulates the same time steps
        from 0), so for the package's own trajectories (frozen dataclasses, pure functions of t)
        the samples are memoized per trajectory: after the first episode a step looks them up
        instead of calling ``sample`` (~5 us). At most one episode of instants is kept.
        """
        trajectory = self.trajectory
        memo = self._desired_memo
        if memo is None or memo[0] is not trajectory:
            memo = self._desired_memo = (trajectory, {} if _is_pure(trajectory) else None)
        table = memo[1]
        if table is not None:
            hit = table.get(t)
            if hit is not None:
                return hit
        p_d, v_d, a_d = trajectory.sample(t)
        value = (
            *np.asarray(p_d, dtype=float).tolist(),
            *np.asarray(v_d, dtype=float).tolist(),
            *np.asarray(a_d, dtype=float).tolist(),
        )
        if table is not None and len(table) <= self._max_steps:
            table[t] = value
        return value

    def _warning_count(self) -> int:
        n = self._warning_numbers.tolist()
        return n[0] + n[1] + n[2]

    def _observe(self, act0, act1, act2, torque, saturated, n_clipped, q=None, w=None):
        """(observation, info, reward) of the current state; (act0, act1, act2) is the clipped
        action, q and w the state as lists of floats when the caller has them already. Keeps the
        observation's values in ``_last_obs`` (for the unstable case), so the returned array is the
        caller's own."""
        t = self.data.time
        q1, q2, q3 = self._qpos.tolist() if q is None else q
        w1, w2, w3 = self._qvel.tolist() if w is None else w
        l1, l2, l3 = self._lengths_values
        sin, cos = math.sin, math.cos
        s1, c1 = sin(q1), cos(q1)
        q12 = q1 + q2 + self._elbow_offset
        s12, c12 = sin(q12), cos(q12)
        alpha = q12 + q3 - self._elbow_offset
        s123, c123 = sin(alpha), cos(alpha)
        w12 = w1 + w2
        w123 = w12 + w3
        x = l1 * c1 + l2 * s12 + l3 * s123
        y = -l1 * s1 + l2 * c12 + l3 * c123
        dx = -l1 * s1 * w1 + l2 * c12 * w12 + l3 * c123 * w123
        dy = -l1 * c1 * w1 - l2 * s12 * w12 - l3 * s123 * w123
        pd0, pd1, pd2, vd0, vd1, vd2, ad0, ad1, ad2 = self._desired(t)
        x_desired = np.array((pd0, pd1, pd2))
        ex, ey = x - pd0, y - pd1
        ealpha = (alpha - pd2 + math.pi) % (2 * math.pi) - math.pi
        evx, evy, evalpha = dx - vd0, dy - vd1, w123 - vd2
        pos_err = math.hypot(ex, ey)
        ori_err = abs(ealpha)

        action = (act0, act1, act2)
        terms = reward_terms(self.reward_weights, pos_err, ori_err, action, self._previous_action)
        self._previous_action = action

        ps, es, vs, clip = POSITION_OBS_SCALE, POSITION_ERROR_OBS_SCALE, VELOCITY_ERROR_OBS_SCALE, ERROR_OBS_CLIP
        jv, tv, ta = JOINT_VELOCITY_OBS_SCALE, TASK_VELOCITY_OBS_SCALE, TASK_ACCELERATION_OBS_SCALE
        ox, oy = OBS_ORIGIN
        time_left = 1.0 - t / self.trajectory.duration
        if not time_left > 0.0:  # max(0.0, .) without the call; also maps -0.0 to 0.0 as max did
            time_left = 0.0
        e0, e1, e2, e3, e4, e5 = es * ex, es * ey, es * ealpha, vs * evx, vs * evy, vs * evalpha
        # The clips below are min(clip, max(-clip, e)) spelled out (also for a NaN: -clip).
        values = (
            s1, sin(q2), sin(q3),
            c1, cos(q2), cos(q3),
            jv * w1, jv * w2, jv * w3,
            ps * (x - ox), ps * (y - oy), alpha,
            tv * dx, tv * dy, tv * w123,
            ps * (pd0 - ox), ps * (pd1 - oy), pd2,
            tv * vd0, tv * vd1, tv * vd2,
            ta * ad0, ta * ad1, ta * ad2,
            (e0 if e0 < clip else clip) if e0 > -clip else -clip,
            (e1 if e1 < clip else clip) if e1 > -clip else -clip,
            (e2 if e2 < clip else clip) if e2 > -clip else -clip,
            (e3 if e3 < clip else clip) if e3 > -clip else -clip,
            (e4 if e4 < clip else clip) if e4 > -clip else -clip,
            (e5 if e5 < clip else clip) if e5 > -clip else -clip,
            time_left,
        )  # fmt: skip
        if self.observe_previous_action:
            values += action
        obs = np.array(values)
        if self.observation_noise_scale > 0.0:
            obs += self.np_random.normal(0.0, self.observation_noise_scale, obs.shape[0])
            values = obs.copy()
        self._last_obs = values
        info = {
            "time": t,
            "q": self._qpos.copy(),
            "dq": self._qvel.copy(),
            "x": np.array((x, y, alpha)),
            "x_desired": x_desired,
            "position_error": pos_err,
            "orientation_error": ori_err,
            "torque": torque,
            "saturated": saturated,
            "clipped_actions": n_clipped,
            **terms,
            "payload": self._episode_payload,
            "friction_scale": self._episode_friction,
        }
        return obs, info, sum(terms.values())

    # --- rendering ----------------------------------------------------------------------------

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self._renderer is None:
            self._renderer = CheckedRenderer(
                self.model, self.data, width=self._width, height=self._height, camera_name="side"
            )
        x_d = self.trajectory.sample(float(self.data.time))[0]
        self.data.mocap_pos[self._target_mocap] = (x_d[0], -0.04, x_d[1])  # in front of the arm
        mujoco.mj_kinematics(self.model, self.data)  # place the marker; the state is untouched
        return self._renderer.render(self.render_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
