"""``PumaTrack-v0``: a torque-controlled planar PUMA tracking an operational-space trajectory."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar, Literal, Protocol

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from puma_env import kinematics
from puma_env.model import (
    TARGET_BODY,
    TIP_SITE,
    link_lengths,
    load_model,
    nominal_friction,
    set_friction,
    set_payload,
    torque_limits,
)
from puma_env.trajectories import check_feasible, preset, trajectory_from_config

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

_UNSTABLE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
)


class ResidualBase(Protocol):
    """What residual mode needs of a controller (``controllers.OperationalSpaceController`` is one)."""

    def reset(self, trajectory: Any) -> None: ...

    def __call__(self, t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class RewardWeights:
    """reward = position + orientation + effort, each a named term in ``info``:

    * ``reward_position = position * (1 - tanh(|e_xy| / position_scale))`` (bounded, in [0, position])
    * ``reward_orientation = -orientation * |e_alpha|``
    * ``reward_effort = -effort * |a|^2`` (a: the clipped action)
    """

    position: float = 1.0
    position_scale: float = 0.05  # m
    orientation: float = 0.1  # 1/rad
    effort: float = 0.001

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ValueError(f"reward weight {f.name} must be a finite number >= 0, got {value!r}")
        if self.position_scale <= 0:
            raise ValueError(f"reward weight position_scale must be > 0 [m], got {self.position_scale!r}")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, float]) -> RewardWeights:
        valid = [f.name for f in fields(cls)]
        unknown = sorted(set(mapping) - set(valid))
        if unknown:
            raise ValueError(f"unknown reward weight(s) {unknown}; valid: {valid}")
        return cls(**dict(mapping))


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

    The plant is ``puma_env.model.load_model`` (1 ms physics); one env step holds the torque for
    ``frame_skip`` physics steps. The task frame is x forward, y up, alpha = q1 + q2 + q3.

    ## Action space

    ``Box(-1, 1, (3,), float32)``: joint torques as fractions of the model's torque limits
    (``actuator_ctrlrange``: 156.4, 89.4, 20.1 Nm). Finite values outside [-1, 1] are clipped and
    counted (``info["clipped_actions"]``); a non-finite action or a wrong shape raises
    ``ValueError`` and leaves the state untouched. With ``action_mode="residual"`` the applied torque
    is ``residual_controller(t, q, dq) + action * residual_scale * limits``, clipped to the limits.

    ## Observation space

    ``Box(-inf, inf, (31,), float64)``, always finite:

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

    ## Rewards

    ``reward = reward_position + reward_orientation + reward_effort`` (see ``RewardWeights``):
    ``1 - tanh(|e_xy| / 0.05 m)`` minus ``0.1 |e_alpha|`` minus ``0.001 |a|²`` by default. The terms
    are in ``info``. Each step the reward lies in [-0.1 pi - 0.003, 1].

    ## Starting state

    The trajectory's first point by inverse kinematics on the lab's elbow-down branch, at rest,
    with q and dq perturbed by ``U(-reset_noise_scale, reset_noise_scale)``.

    ## Episode end

    Truncation at the trajectory's end (2000 steps for ``blended_circles`` at 100 Hz). Termination
    when the position error exceeds ``max_position_error`` or the simulation becomes unstable
    (a MuJoCo bad-qacc/qvel/qpos warning); ``info["termination_reason"]`` says which
    (``"position_error"``, ``"unstable"``). A NaN never leaves the env.

    ## Info

    ``time`` [s], ``q``, ``dq``, ``x``, ``x_desired`` (x, y, alpha), ``position_error`` [m],
    ``orientation_error`` [rad], ``torque`` [Nm applied], ``saturated`` (bool per joint: the
    commanded torque reached the limit), ``clipped_actions``, ``reward_position``,
    ``reward_orientation``, ``reward_effort``, ``payload`` [kg], ``friction_scale``,
    ``termination_reason``.

    ## Arguments

    | argument | default | meaning |
    |----------|---------|---------|
    | trajectory | 'blended_circles' | preset name, config mapping or trajectory object |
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
    | render_mode | None | None, "human" or "rgb_array" |
    | width | 640 | render width [px] |
    | height | 480 | render height [px] |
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
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
    ) -> None:
        self.trajectory = self._make_trajectory(trajectory)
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
                "action_mode='residual' needs residual_controller, e.g. "
                "controllers.OperationalSpaceController()"
            )
        self.action_mode: ActionMode = action_mode
        self.residual_controller = residual_controller
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode

        path = None
        if render_mode is not None:
            times = np.linspace(0.0, self.trajectory.duration, 240)
            path = self.trajectory.sample(times)[0][:, :2]
        self.model = load_model(friction_scale=self.friction_scale, payload=self.payload, path_points=path)
        self.data = mujoco.MjData(self.model)
        physics_dt = self.model.opt.timestep
        self.frame_skip = self._frame_skip(frame_skip, control_dt, physics_dt)
        self.dt = self.frame_skip * physics_dt
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.dt)}
        check_feasible(self.trajectory, self.model).raise_if_infeasible()

        self.torque_limits = torque_limits(self.model)
        self._lengths = link_lengths(self.model)
        self._nominal_friction = nominal_friction(load_model())
        self._max_steps = round(self.trajectory.duration / self.dt)
        self._residual_limits = self.residual_scale * self.torque_limits
        self._target_mocap = self.model.body(TARGET_BODY).mocapid[0]
        self._tip_site = self.model.site(TIP_SITE).id

        self.action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (OBS_SIZE,), np.float64)
        self._renderer = None
        self._width, self._height = int(width), int(height)
        self._steps = 0
        self._episode_payload = self.payload
        self._episode_friction = self.friction_scale
        self._last_obs = np.zeros(OBS_SIZE)
        self._last_info: dict[str, Any] = {}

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
        x0 = self.trajectory.sample(0.0)[0]
        q0 = kinematics.inverse(x0, elbow="down", lengths=self._lengths)
        noise = self.reset_noise_scale
        d.qpos[:] = q0 + rng.uniform(-noise, noise, 3)
        d.qvel[:] = rng.uniform(-noise, noise, 3)
        mujoco.mj_forward(m, d)
        self._warnings = self._warning_count()
        self._steps = 0
        self._episode_clipped = 0
        if self.residual_controller is not None:
            self.residual_controller.reset(self.trajectory)
        zero = np.zeros(3)
        obs, info = self._observe(np.zeros(3), zero, np.zeros(3, dtype=bool), 0)
        info["termination_reason"] = None
        self._last_obs, self._last_info = obs, info
        if self.render_mode == "human":
            self.render()
        return obs.copy(), info

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (3,):
            raise ValueError(f"action must have shape (3,), got shape {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite, got {a.tolist()}")
        clipped = np.clip(a, -1.0, 1.0)
        n_clipped = int(np.count_nonzero(clipped != a))
        self._episode_clipped += n_clipped
        m, d = self.model, self.data
        limits = self.torque_limits
        if self.action_mode == "residual":
            base = self.residual_controller(float(d.time), d.qpos.copy(), d.qvel.copy())
            command = base + clipped * self._residual_limits
        else:
            command = clipped * limits
        if self.torque_noise_scale > 0.0:
            command = command + self.np_random.normal(0.0, self.torque_noise_scale, 3) * limits
        saturated = np.abs(command) >= limits
        torque = np.clip(command, -limits, limits)
        d.ctrl[:] = torque
        mujoco.mj_step(m, d, nstep=self.frame_skip)
        self._steps += 1

        if self._warning_count() != self._warnings or not (
            np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
        ):
            # MuJoCo has reset or corrupted the state: end the episode on the last finite observation.
            info = dict(self._last_info)
            info.update(termination_reason="unstable", torque=torque.copy(), saturated=saturated)
            return self._last_obs.copy(), 0.0, True, False, info

        obs, info = self._observe(clipped, torque, saturated, n_clipped)
        reward = info["reward_position"] + info["reward_orientation"] + info["reward_effort"]
        terminated = info["position_error"] > self.max_position_error
        info["termination_reason"] = "position_error" if terminated else None
        truncated = self._steps >= self._max_steps and not terminated
        self._last_obs, self._last_info = obs, info
        if self.render_mode == "human":
            self.render()
        return obs.copy(), float(reward), bool(terminated), bool(truncated), info

    # --- observation, reward, info ------------------------------------------------------------

    def _warning_count(self) -> int:
        return sum(self.data.warning[w].number for w in _UNSTABLE_WARNINGS)

    def _observe(self, action, torque, saturated, n_clipped):
        d = self.data
        t = float(d.time)
        q1, q2, q3 = d.qpos
        w1, w2, w3 = d.qvel
        l1, l2, l3 = self._lengths
        s1, c1 = math.sin(q1), math.cos(q1)
        s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
        s123, c123 = math.sin(q1 + q2 + q3), math.cos(q1 + q2 + q3)
        w12, w123 = w1 + w2, w1 + w2 + w3
        x = l1 * c1 + l2 * s12 + l3 * s123
        y = -l1 * s1 + l2 * c12 + l3 * c123
        alpha = q1 + q2 + q3
        dx = -l1 * s1 * w1 + l2 * c12 * w12 + l3 * c123 * w123
        dy = -l1 * c1 * w1 - l2 * s12 * w12 - l3 * s123 * w123
        p_d, v_d, a_d = self.trajectory.sample(t)
        ex, ey = x - p_d[0], y - p_d[1]
        ealpha = (alpha - p_d[2] + math.pi) % (2 * math.pi) - math.pi
        evx, evy, evalpha = dx - v_d[0], dy - v_d[1], w123 - v_d[2]
        pos_err = math.hypot(ex, ey)

        w = self.reward_weights
        r_pos = w.position * (1.0 - math.tanh(pos_err / w.position_scale))
        r_ori = -w.orientation * abs(ealpha)
        r_eff = -w.effort * float(action @ action)

        ps, es, vs, clip = POSITION_OBS_SCALE, POSITION_ERROR_OBS_SCALE, VELOCITY_ERROR_OBS_SCALE, ERROR_OBS_CLIP
        ox, oy = OBS_ORIGIN
        time_left = max(0.0, 1.0 - t / self.trajectory.duration)
        obs = np.array(
            [
                math.sin(q1), math.sin(q2), math.sin(q3),
                math.cos(q1), math.cos(q2), math.cos(q3),
                JOINT_VELOCITY_OBS_SCALE * w1, JOINT_VELOCITY_OBS_SCALE * w2, JOINT_VELOCITY_OBS_SCALE * w3,
                ps * (x - ox), ps * (y - oy), alpha,
                TASK_VELOCITY_OBS_SCALE * dx, TASK_VELOCITY_OBS_SCALE * dy, TASK_VELOCITY_OBS_SCALE * w123,
                ps * (p_d[0] - ox), ps * (p_d[1] - oy), p_d[2],
                TASK_VELOCITY_OBS_SCALE * v_d[0], TASK_VELOCITY_OBS_SCALE * v_d[1], TASK_VELOCITY_OBS_SCALE * v_d[2],
                TASK_ACCELERATION_OBS_SCALE * a_d[0], TASK_ACCELERATION_OBS_SCALE * a_d[1],
                TASK_ACCELERATION_OBS_SCALE * a_d[2],
                min(clip, max(-clip, es * ex)), min(clip, max(-clip, es * ey)), min(clip, max(-clip, es * ealpha)),
                min(clip, max(-clip, vs * evx)), min(clip, max(-clip, vs * evy)), min(clip, max(-clip, vs * evalpha)),
                time_left,
            ]
        )  # fmt: skip
        if self.observation_noise_scale > 0.0:
            obs += self.np_random.normal(0.0, self.observation_noise_scale, OBS_SIZE)
        info = {
            "time": t,
            "q": d.qpos.copy(),
            "dq": d.qvel.copy(),
            "x": np.array([x, y, alpha]),
            "x_desired": np.array(p_d, dtype=float),
            "position_error": pos_err,
            "orientation_error": abs(ealpha),
            "torque": np.array(torque, dtype=float),
            "saturated": saturated,
            "clipped_actions": n_clipped,
            "reward_position": r_pos,
            "reward_orientation": r_ori,
            "reward_effort": r_eff,
            "payload": self._episode_payload,
            "friction_scale": self._episode_friction,
        }
        return obs, info

    # --- rendering ----------------------------------------------------------------------------

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self._renderer is None:
            from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

            self._renderer = MujocoRenderer(
                self.model, self.data, width=self._width, height=self._height, camera_name="side"
            )
        x_d = self.trajectory.sample(float(self.data.time))[0]
        self.data.mocap_pos[self._target_mocap] = (x_d[0], 0.0, x_d[1])
        mujoco.mj_kinematics(self.model, self.data)  # place the marker; the state is untouched
        return self._renderer.render(self.render_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
