"""``PumaTrack-v0``: a torque-controlled planar PUMA tracking an operational-space trajectory.

The single env is the batched core (``puma_env.core``) with one env; ``puma_env.vector`` is the
same core over N envs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from puma_env.batch import STATE_SPEC
from puma_env.core import TrackingCore
from puma_env.model import TARGET_BODY, PlantName
from puma_env.observation import OBS_SIZE
from puma_env.options import (
    ACTION_MODES,
    RANDOM_TRAJECTORY,
    ActionMode,
    ResidualBase,
    Sensors,
    env_options,
    is_sampled,
    make_task,
    resolve_frame_skip,
)
from puma_env.plants import EnvPlant, PlantSet, check_feasible_at_ranges, check_feasible_on
from puma_env.rendering import CheckedRenderer, check_render_mode, place_for_frame, render_size
from puma_env.rewards import RewardWeights
from puma_env.robot_model import RobotModelName
from puma_env.trajectories.sampler import PathDistribution
from puma_env.validation import check_reset_options

PREVIOUS_ACTION_OBS_SIZE = OBS_SIZE + 3  # with observe_previous_action=True

__all__ = [
    "ACTION_MODES",
    "OBS_SIZE",
    "PREVIOUS_ACTION_OBS_SIZE",
    "RANDOM_TRAJECTORY",
    "ActionMode",
    "PathDistribution",
    "PumaTrackEnv",
    "ResidualBase",
    "RewardWeights",
]


def scalar_info(info: Mapping[str, np.ndarray], i: int = 0) -> dict[str, Any]:
    """Env i's entries of a batched info (copies): arrays for per-joint values, Python scalars
    (float, int, bool, None, str) for the rest."""
    return {key: value[i].copy() if value.ndim == 2 else value.item(i) for key, value in info.items()}


def env_infos(info: Mapping[str, np.ndarray]) -> list[dict[str, Any]]:
    """``[scalar_info(info, i) for each env i]``, one conversion per key instead of one per key and
    env (the per-joint arrays are rows of one copy per key)."""
    columns = [list(value.copy()) if value.ndim == 2 else value.tolist() for value in info.values()]
    keys = list(info)
    return [dict(zip(keys, row, strict=False)) for row in zip(*columns, strict=False)]  # strict: 2x the cost


class PumaTrackEnv(gym.Env):
    """A torque-controlled planar PUMA 560 tracking an operational-space trajectory.

    The plant is ``puma_env.model.load_model(plant=plant)`` (1 ms physics); one env step holds the torque for
    ``frame_skip`` physics steps. The task frame is x forward, y up, alpha = q1 + q2 + q3.

    # Action space

    ``Box(-1, 1, (3,), float32)``: joint torques as fractions of the model's torque limits
    (``actuator_ctrlrange``: 156.4, 89.4, 20.1 Nm; ``env.unwrapped.torque_limits``, what
    ``controllers.torques_to_action`` divides a torque by). Finite values outside [-1, 1] are clipped and
    counted (``info["clipped_actions"]``); a non-finite action or a wrong shape raises
    ``ValueError`` and leaves the state untouched. With ``action_mode="residual"`` the applied torque
    is ``residual_controller(t, q, dq) + action * residual_scale * limits``, clipped to the limits;
    the base controller is reset with the episode's path as a ``TabulatedTrajectory`` (its samples
    at the control instants computed once, so the controller's per-step sampling is a lookup). An
    env steps with the controller it is given (``env.residual_controller``), or with a deep copy of
    it when another live env already does (``gym.make_vec``'s "sync" mode and SB3's ``DummyVecEnv``
    pass every env the same arguments; the envs must not share one path and state).

    # Observation space

    ``Box(-inf, inf, (31,), float64)``, always finite; 3 entries more with each of
    ``observe_previous_action=True`` and ``observe_error_integral=True`` (in that order: 34 or 37):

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
    | 24-26 | pose error x - x_d, y - y_d [m], alpha - alpha_d [rad] | 50 g, 50 g, 50 g, clipped to ±5 |
    | 27-29 | velocity error [m/s, rad/s] | 5 g, clipped to ±5 |
    | 30    | time left, 1 - t / duration | 1 |
    | 31-33 | previous action (only with observe_previous_action=True) | 1 |
    | 34-36 | pose error integral: sum of (x - x_d) dt [m s, rad s] (observe_error_integral) | 1000, clipped to ±5 |

    g is ``error_observation_gain`` (1 by default): a larger g resolves finer errors and saturates
    sooner (the pose error at 0.1 / g m or rad, the velocity error at 1 / g m/s or rad/s).

    The bounds stay infinite (Gymnasium's checker warns that they are "probably too low/high"):
    the joint and tip velocities have no bound the env could promise short of clipping them, which
    would hide a falling arm; SB3 never reads an observation space's bounds; and SB3's ``load(...,
    env=env)`` refuses an env whose observation space differs from the saved one, so bounding it
    would break every policy saved on this env (the shipped ones in ``policies/`` among them).

    # Rewards

    ``reward = reward_position + reward_orientation + reward_effort + reward_smoothness``
    (``puma_env.rewards``; a is the clipped action, a_prev the previous step's, zero after a reset; in
    residual mode a is the residual as fractions of residual_scale x the limits, whatever the scale):

    | term | formula | default weights |
    |------|---------|-----------------|
    | reward_position | position (1 - tanh(abs(e_xy) / position_scale)) | 1.0, 0.05 m |
    | reward_orientation | orientation (1 - tanh(abs(e_alpha) / orientation_scale)) | 1.0, 0.3125 rad |
    | reward_effort | -effort sum(a²) | 0.001 |
    | reward_smoothness | -smoothness sum((a - a_prev)²) | 1.0 |

    The terms are in ``info``. Each step the reward lies in ``RewardWeights().bounds`` ([-12.003, 2]).
    Where nothing is earned, at a reset and on the step an episode ends as unstable, the reward
    and each term are 0 (and on a vector env's autoreset step, and for an env that
    ``autoreset_mode="disabled"`` holds frozen).

    # Sensors

    What the robot measures, ``sensors`` (``puma_env.options.SENSORS``); ``robot_model`` is the model
    it believes it is (``puma_env.robot_model``: ``"seed"``, ``"pumasim"`` or a model file):

    | sensors | the observation's tip pose and velocity (9-14), errors (24-29) and error integral |
    |---------|-------------------------------------------------------------------------------|
    | encoders | the joint encoders' q, dq through the robot model's kinematics |
    | encoders+tracker | an external tracker: the plant's true tip |

    Rewards, termination and ``info["x"]``, ``info["position_error"]`` are always the true tip's;
    ``info["x_measured"]``, ``info["dx_measured"]`` are the robot's view (noise-free, as ``info["q"]``;
    ``observation_noise_scale`` adds its noise to every observation entry after). On a plant whose geometry
    is the robot model's (the default plant with ``robot_model="seed"``) the two are equal. With a
    tracker, ``puma-eval`` hands analytic controllers the measured tip too (``ctrl(t, q, dq,
    tip_pose=..., tip_velocity=...)``), and a residual base controller gets it the same way.

    # Starting state

    The trajectory's first point by inverse kinematics on the lab's elbow-down branch, at rest,
    with q and dq perturbed by ``U(-reset_noise_scale, reset_noise_scale)``.

    # Episode end

    Truncation at the trajectory's end (2000 steps for ``blended_circles`` at 100 Hz; each sampled
    path's own duration with ``trajectory="random"``). Termination
    when the position error exceeds ``max_position_error`` or the simulation becomes unstable
    (a MuJoCo bad-qacc/qvel/qpos warning); ``info["termination_reason"]`` says which
    (``"position_error"``, ``"unstable"``). A NaN never leaves the env.

    # Info

    ``time`` [s], ``q``, ``dq``, ``x``, ``x_desired`` (x, y, alpha), ``position_error`` [m],
    ``orientation_error`` [rad] (all of the true tip), ``x_measured``, ``dx_measured`` (the tip pose
    and velocity the robot measures, see Sensors), ``torque`` [Nm applied], ``saturated`` (bool per joint: the
    commanded torque reached the limit), ``clipped_actions``, ``reward_position``,
    ``reward_orientation``, ``reward_effort``, ``reward_smoothness``, ``payload`` [kg],
    ``friction_scale``, ``inertia_scale``, ``termination_reason``.

    # Tasks

    ``trajectory="random"`` draws a new feasible path at every ``reset`` from the env's seeded RNG
    (``puma_env.trajectories.sampler``: circles, blended circles, polylines of 3-6 points and words,
    5-20 s, tool angle in [-0.5, 0.5] rad); a ``PathDistribution`` instead of "random" draws from
    its own ranges. ``env.unwrapped.trajectory`` is the episode's path. Before the first reset it
    is a fixed draw. Feasible means on the env's plant before randomization: with
    ``payload_range``, ``friction_scale_range`` or ``inertia_scale_range`` a drawn plant may need
    more than the torque limits on part of a path, where the torque is clipped (``info["saturated"]``).
    Each end of a range is checked as the single value is (``payload=``, ``friction_scale=``): a
    number, not a bool or a string, and a fixed path feasible on the plant drawn at that end alone.

    # Arguments

    The scales have upper bounds (``puma_env.options.SCALE_MAXIMA``), each where a larger value
    means nothing more: ``observation_noise_scale`` <= 5, a std of 1 m on the observed tip position
    (5 per m), the arm's whole reach, and the whole clipped range of the observed errors;
    ``reset_noise_scale`` <= pi, as U(-pi, pi) on a joint angle already reaches every angle of a
    turn (on a joint velocity, half a turn a second: a start far off any path); ``residual_scale``
    <= 2, with which the residual reaches every torque within the limits from any base torque
    within them (far larger scales would overflow into inf or NaN output); ``torque_noise_scale``
    <= 1, a std of the whole limit, whose 2 sigma reaches every torque within the limits from any
    command within them (the clip makes a larger noise a coin flip between the limits).

    | argument | default | meaning |
    |----------|---------|---------|
    | trajectory | 'blended_circles' | preset name, 'random', PathDistribution, config mapping or trajectory object |
    | frame_skip | None | physics steps (1 ms) per env step, 1-1000; None: control_dt's, else 10 (100 Hz) |
    | control_dt | None | control step [s] instead of frame_skip (None, or agreeing with it); n x 1 ms, at most 1 s |
    | friction_scale | 1.0 | plant friction relative to nominal (0 = off) |
    | payload | 0.0 | point mass at the tool tip [kg] |
    | torque_noise_scale | 0.0 | std of Gaussian torque noise, fraction of each limit, <= 1 |
    | observation_noise_scale | 0.0 | std of Gaussian noise on the scaled observation, <= 5 (1 m of tip position) |
    | reward_weights | None | RewardWeights or mapping; None = defaults |
    | reset_noise_scale | 0.001 | half-width of the uniform start perturbation [rad, rad/s], <= pi |
    | max_position_error | 0.3 | termination bound on the position error [m] |
    | action_mode | 'torque' | "torque" or "residual" |
    | residual_controller | None | base controller for residual mode (only there) |
    | residual_scale | 0.1 | residual action range, fraction of the limits, <= 2 |
    | payload_range | None | (low, high) kg drawn per episode, overrides payload |
    | friction_scale_range | None | (low, high) drawn per episode, overrides friction_scale |
    | inertia_scale_range | None | (low, high) drawn per episode: a factor on the links' and motors' inertia, 0.1-10 |
    | observe_previous_action | False | append the previous clipped action to the observation |
    | observe_error_integral | False | append the pose error's integral over the episode to the observation |
    | error_observation_gain | 1.0 | g, the factor on the scales of the observed errors (24-29), before their clip |
    | render_mode | None | None, "human" or "rgb_array" |
    | width | 640 | render width [px] |
    | height | 480 | render height [px] |
    | plant | 'default' | "default" (seed chain) or "pumasim" (the course simulator), ``puma_env.model.Plant`` |
    | sensors | 'encoders' | what the robot measures: "encoders" or "encoders+tracker" (see Sensors) |
    | robot_model | 'seed' | the robot's own model for its encoder view: "seed", "pumasim" or a model file |
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 100}

    def __init__(
        self,
        trajectory: str | Mapping[str, Any] | Any = "blended_circles",
        frame_skip: int | None = None,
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
        inertia_scale_range: tuple[float, float] | None = None,
        observe_previous_action: bool = False,
        observe_error_integral: bool = False,
        error_observation_gain: float = 1.0,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        plant: PlantName = "default",
        sensors: Sensors = "encoders",
        robot_model: RobotModelName = "seed",
    ) -> None:
        env_plant = EnvPlant(plant, payload, friction_scale, torque_noise_scale)  # checks each value
        sampled = is_sampled(trajectory)
        fixed = None if sampled else make_task(trajectory, None)
        self.options = env_options(locals(), self)
        for source in (env_plant, self.options):  # the validated arguments as attributes (env.payload, ...)
            for field in fields(source):
                setattr(self, field.name, getattr(source, field.name))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        check_render_mode(render_mode)  # no display or GL backend: a clear error now, not a crash later
        self.render_mode = render_mode
        self._width, self._height = render_size(width, height)
        path = None
        if render_mode is not None and not sampled:
            times = np.linspace(0.0, fixed.duration, 240)
            path = fixed.sample(times)[0][:, :2]
        plants = PlantSet([env_plant], self.options.randomized, path_points=path)
        model = plants.model
        self.frame_skip = resolve_frame_skip(frame_skip, control_dt, model.opt.timestep)
        self.dt = self.frame_skip * model.opt.timestep
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.dt)}
        if fixed is not None:
            check_feasible_on(fixed, env_plant, model)
            check_feasible_at_ranges(fixed, plants, 0, self.options)
        # A sampled path is checked on the env's plant before randomization, as the vector env's
        # are: the env's own model is the episode's randomized copy, so checking on it would make
        # the path depend on the last episode's draw.
        task = make_task(trajectory, plants.shared_models[0]) if sampled else fixed
        self.core = TrackingCore(self.options, [task], plants, self.frame_skip, single=True)
        self.torque_limits = self.core.torque_limits
        self.action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.core.obs_size,), np.float64)
        self._renderer = None
        self._data: mujoco.MjData | None = None
        self._target_mocap = model.body(TARGET_BODY).mocapid[0]

    @property
    def trajectory(self) -> Any:
        """The episode's path (with a sampled task: this episode's draw)."""
        return self.core.trajectories[0]

    @property
    def model(self) -> mujoco.MjModel:
        """The plant of this env (its payload and friction are this episode's)."""
        return self.core.models[0]

    @property
    def data(self) -> mujoco.MjData:
        """An ``MjData`` holding the current state (positions computed), for rendering and
        inspection. The simulation's state lives in the core: writing here changes nothing."""
        if self._data is None:
            self._data = mujoco.MjData(self.model)
        mujoco.mj_setState(self.model, self._data, self.core.plants.state[0], STATE_SPEC)
        mujoco.mj_forward(self.model, self._data)
        return self._data

    @property
    def np_random(self) -> np.random.Generator:
        """Gymnasium's generator of the env, the source of each of its random numbers (see Tasks and
        Arguments): one assigned here is drawn from at the next step, not at the next reset only."""
        return gym.Env.np_random.fget(self)

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        gym.Env.np_random.fset(self, value)
        self.core.rngs[0] = value

    # --- Gymnasium API ------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode (its path, the plant's draws and the start state, see Starting state);
        ``seed`` reseeds the env's generator. ``options`` takes no key. Returns ``(obs, info)``."""
        check_reset_options(options, ())  # this env reads none; a key given is a mistake, not a no-op
        super().reset(seed=seed)
        self.core.rngs[0] = self.np_random
        obs, info = self.core.reset()
        if self.render_mode == "human":
            self.render()
        return obs[0].copy(), scalar_info(info)

    def step(self, action):
        """Apply ``action`` (3,) for ``frame_skip`` physics steps. Returns ``(obs, reward, terminated,
        truncated, info)``, the reward a float, the flags bools, ``info`` as listed under Info."""
        obs, reward, terminated, truncated, info = self.core.step(action)  # checks the action
        if self.render_mode == "human":
            self.render()
        return obs[0].copy(), reward.item(0), terminated.item(0), truncated.item(0), scalar_info(info)

    # --- rendering ----------------------------------------------------------------------------

    def render(self):
        """The current frame, a (height, width, 3) uint8 RGB array with ``render_mode="rgb_array"``;
        with ``"human"`` it is drawn in a window and None returned; without a render mode, a warning
        and None."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        data = self.data
        if self._renderer is None:
            self._renderer = CheckedRenderer(self.model, data, "side", self._width, self._height)
        place_for_frame(self.model, data, self._target_mocap, self.trajectory)
        return self._renderer.render(self.render_mode)

    def close(self) -> None:
        """Close the renderer (its window or GL context) and the env's simulation."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self.core.close()
