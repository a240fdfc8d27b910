"""``PumaTrack-v0`` over N envs in one batch: a native ``gymnasium.vector.VectorEnv``.

    envs = gym.make_vec("PumaTrack-v0", num_envs=64, vectorization_mode="vector_entry_point")

Each control step is one ``mujoco.rollout`` call for all envs (``puma_env.batch``). Env i behaves
exactly as a single ``PumaTrack-v0`` reset with seed ``seed + i`` (``reset(seed=seed)``; a list
gives each env its own seed, as Gymnasium's ``SyncVectorEnv`` does). Autoreset follows
Gymnasium 1.x's default ``NEXT_STEP`` mode: the step that ends an episode returns its last
observation; the next ``step`` resets that env (its action is ignored) and returns the reset
observation with reward 0 and both flags False.

``info`` is batched: every key of the single env's info as an array with a leading env axis
(``termination_reason`` an object array of None / "position_error" / "unstable"), each with
Gymnasium's ``_key`` mask (all True in ``NEXT_STEP`` mode: every env reports every key every step;
False for the envs that ``autoreset_mode="disabled"`` holds frozen).

Arguments: ``num_envs`` (at most as many envs as the memory available holds, ``ENV_BYTES`` an env:
a larger one is refused with a ``ValueError`` naming the largest that fits, before any env is built;
not checked where the memory available is not known, off Linux), ``autoreset_mode`` (``NEXT_STEP``,
the default, or ``DISABLED``), ``max_episode_steps`` (None, the default: an episode is its path's
duration; K: its K-th step is truncated, terminated or not, as ``gym.make(...,
max_episode_steps=K)``'s ``TimeLimit`` truncates a single env; ``gym.make_vec`` passes it here) and
those of ``PumaTrackEnv``, with these extensions:
``trajectory``, ``plant``, ``payload``, ``friction_scale`` and ``torque_noise_scale`` each take one
value for every env or a list of ``num_envs`` values (env i gets the i-th, ``puma_env.plants``),
and ``residual_controller`` must work over the batch (``ctrl.reset(trajectories, env_ids)``,
``ctrl(t, q, dq)`` on (N,) and (N, 3) arrays). ``render_mode="rgb_array"``: ``render()`` returns
one frame per env (the arm on its own plant and its target, as env i's single env draws them; the
single env also draws a fixed path).

As ``SyncVectorEnv`` over ``gym.make``'d envs: ``step`` and ``render`` before an env's first reset
raise ``gymnasium.error.ResetNeeded``; every random number comes from the env's ``np_random`` (env
i's generator is seeded with ``seed + i`` by ``reset(seed=seed)``, else drawn from ``np_random`` at
its first reset, and anew for every env when ``np_random`` is assigned).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from puma_env import memory
from puma_env.batch import STATE_SPEC
from puma_env.core import TrackingCore
from puma_env.memory import size_text
from puma_env.model import TARGET_BODY, Plant, PlantName
from puma_env.options import (
    ActionMode,
    ResidualBase,
    Sensors,
    env_options,
    make_tasks,
    resolve_frame_skip,
)
from puma_env.plants import PlantSet, check_feasible_at_ranges, check_feasible_on, env_plants
from puma_env.rendering import CheckedRenderer, check_render_mode, place_for_frame, render_size
from puma_env.rewards import RewardWeights
from puma_env.robot_model import RobotModelName
from puma_env.trajectories.sampler import PathSampler
from puma_env.validation import check_reset_options, check_whole


def batched_info(info: Mapping[str, np.ndarray], mask: np.ndarray) -> dict[str, Any]:
    """Copies of the core's info with Gymnasium's ``_key`` masks (the envs reported), each its own
    array, as ``SyncVectorEnv`` makes them: none is the caller's ``reset_mask`` or another key's."""
    out: dict[str, Any] = {key: value.copy() for key, value in info.items()}
    for key in info:
        out[f"_{key}"] = np.array(mask, dtype=bool)
    return out


def _autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    """``mode`` as one of the modes this env supports: an ``AutoresetMode``, its value
    (``"NextStep"``) or its name in lower case (``"next_step"``)."""
    for supported in PumaTrackVectorEnv.AUTORESET_MODES:
        if mode is supported or mode in (supported.value, supported.name.lower()):
            return supported
    names = ", ".join(repr(m.name.lower()) for m in PumaTrackVectorEnv.AUTORESET_MODES)
    raise ValueError(f"autoreset_mode must be one of {names} (or the AutoresetMode), got {mode!r}")


def _is_seed(value: Any) -> bool:
    """Whether ``value`` is a seed Gymnasium takes: a whole number >= 0 (Python's or NumPy's, not a bool)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= 0


def env_seeds(seed: int | Sequence[int | None] | None, num_envs: int) -> list[int | None]:
    """Per-env seeds: ``seed + i`` for an int, the list itself (NumPy integers as ints), or None for all."""
    if seed is None:
        return [None] * num_envs
    if _is_seed(seed):
        return [int(seed) + i for i in range(num_envs)]
    if isinstance(seed, (bool, str, bytes)) or not isinstance(seed, Iterable):
        raise ValueError(
            f"seed must be None, a whole number >= 0 or a list of num_envs={num_envs} of them, got {seed!r}"
        )
    seeds = list(seed)
    if len(seeds) != num_envs:
        raise ValueError(f"seed: a list of seeds must have num_envs={num_envs} entries, got {len(seeds)}")
    for i, s in enumerate(seeds):
        if s is not None and not _is_seed(s):
            raise ValueError(f"seed[{i}] must be None or a whole number >= 0, got {s!r}")
    return [None if s is None else int(s) for s in seeds]


# The RSS one env of the batch takes, built, reset and stepped once, rounded up: 5,418-5,792 bytes
# in the runs of ``python -m benchmarks.memory --per-env 1000 4000`` in benchmarks/RESULTS.md.
ENV_BYTES = 6 * 1024


def check_fits(num_envs: int, name: str = "num_envs") -> None:
    """``ValueError`` (naming the setting ``name``) when ``num_envs`` envs alone (``ENV_BYTES`` each)
    would take more than the memory available (``puma_env.memory.available_memory``; not known: not
    checked), rather than building them until the system kills the process."""
    available = memory.available_memory()
    need = int(num_envs) * ENV_BYTES  # a Python int: a NumPy one would wrap round
    if available is not None and need > available:
        raise ValueError(
            f"{name} must be at most {available // ENV_BYTES} with {size_text(available)} of memory available "
            f"({size_text(ENV_BYTES)} an env), got {num_envs}: its envs alone would take {size_text(need)}"
        )


# The arguments that may take one value per env, and those of the vector env (and ``gym.make_vec``) alone.
PER_ENV_ARGUMENTS: tuple[str, ...] = ("trajectory", "plant", "payload", "friction_scale", "torque_noise_scale")
_VECTOR_ARGUMENTS = ("num_envs", "vectorization_mode", "vector_kwargs", "wrappers", "autoreset_mode")


class PumaTrackVectorEnv(VectorEnv):
    """N planar PUMAs tracking their trajectories in one batch: ``num_envs`` and the arguments of
    ``PumaTrackEnv`` (``help(puma_env.PumaTrackEnv)``), some of them one value per env; the batch,
    autoreset, ``info`` and the extensions: the module doc (``help(puma_env.vector)``)."""

    metadata: ClassVar[dict[str, Any]] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"]}
    AUTORESET_MODES: ClassVar[tuple[AutoresetMode, ...]] = (AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED)

    def __init__(
        self,
        num_envs: int = 1,
        trajectory: str | Mapping[str, Any] | Any = "blended_circles",
        frame_skip: int | None = None,
        control_dt: float | None = None,
        friction_scale: float | Sequence[float] = 1.0,
        payload: float | Sequence[float] = 0.0,
        torque_noise_scale: float | Sequence[float] = 0.0,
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
        plant: PlantName | Sequence[PlantName] = "default",
        sensors: Sensors = "encoders",
        robot_model: RobotModelName = "seed",
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a whole number >= 1, got {num_envs!r}")
        check_fits(num_envs)  # before anything per env is allocated
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array' for the vector env, got {render_mode!r}")
        check_render_mode(render_mode)  # no GL backend: a clear error now, not a crash later
        self._size = render_size(width, height)
        self.num_envs = n = int(num_envs)
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.max_episode_steps = (
            None if max_episode_steps is None else check_whole("max_episode_steps", max_episode_steps, minimum=1)
        )
        self.options = env_options(locals(), self)
        self.env_plants = env_plants(n, plant, payload, friction_scale, torque_noise_scale)
        plants = PlantSet(self.env_plants, self.options.randomized)
        model = plants.model
        self.frame_skip = resolve_frame_skip(frame_skip, control_dt, model.opt.timestep)
        self.dt = self.frame_skip * model.opt.timestep
        tasks = make_tasks(trajectory, n, plants.shared_models)
        checked: set[tuple[int, int]] = set()
        for i, task in enumerate(tasks):  # each path on each plant it runs on, once
            key = (id(task), id(plants.shared_models[i]))
            if not isinstance(task, PathSampler) and key not in checked:  # sampled paths are feasible by construction
                checked.add(key)
                try:
                    check_feasible_on(task, self.env_plants[i], plants.shared_models[i])
                    check_feasible_at_ranges(task, plants, i, self.options)
                except ValueError as error:
                    raise ValueError(f"{error}{'' if len(set(self.env_plants)) == 1 else f' (env {i})'}") from None
        self.core = TrackingCore(self.options, tasks, plants, self.frame_skip)
        self.torque_limits = self.core.torque_limits
        self.render_mode = render_mode
        # Per plant drawn: a model of it, an MjData, the target's mocap index and a renderer (self._drawing).
        self._renderers: dict[Plant, tuple[mujoco.MjModel, mujoco.MjData, int, CheckedRenderer]] = {}
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.dt), "autoreset_mode": self.autoreset_mode}
        self.single_action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (self.core.obs_size,), np.float64)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._autoreset = np.zeros(n, dtype=bool)
        self._env_seeds: list[tuple[np.random.Generator, int] | None] = [None] * n  # env i's generator, its seed

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None):
        """Reset all envs, or those of ``options["reset_mask"]`` (a bool array (N,))."""
        n = self.num_envs
        # Every argument is checked before any state changes: a refused call leaves the env as it was.
        seeds = env_seeds(seed, n)
        options = check_reset_options(options, ("reset_mask",))
        ids: np.ndarray | None = None
        if "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(
                    f"options['reset_mask'] must be a bool array of shape ({n},) with a True, got {mask!r}"
                )
            ids = np.flatnonzero(mask)
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seeds[0])
        self.seed_envs(seeds, None if ids is None else ids.tolist())
        obs, info = self.core.reset(ids)
        if ids is None:
            self._autoreset[:] = False
            return obs.copy(), batched_info(info, np.ones(n, dtype=bool))
        self._autoreset[ids] = False
        full_obs, full_info = self.core.latest()  # the other envs keep their last observation
        return full_obs, batched_info(full_info, mask)

    def step(self, actions: Any):
        """One step of every env. Next-step autoreset: an env whose episode ended at the last step
        resets now. Autoreset disabled: it is frozen until ``reset`` names it (``reset_mask``); it
        costs no physics and repeats its last observation, info and flags with reward 0, and its
        entries of the info's ``_key`` masks are False."""
        if self.autoreset_mode is AutoresetMode.NEXT_STEP:
            obs, reward, terminated, truncated, info = self.core.step(actions, restart=self._autoreset)
            reported = np.ones(self.num_envs, dtype=bool)
        else:
            obs, reward, terminated, truncated, info = self.core.step(actions, frozen=self._autoreset)
            reported = ~self._autoreset
        truncated = self.time_limited(terminated, truncated)
        self._autoreset = terminated | truncated
        return obs.copy(), reward, terminated, truncated, batched_info(info, reported)

    def time_limited(self, terminated: np.ndarray, truncated: np.ndarray) -> np.ndarray:
        """``truncated`` of a step of ``core`` with ``max_episode_steps`` applied (gym.make_vec's time
        limit, as TimeLimit's on a single env: the K-th step is truncated, terminated or not)."""
        if self.max_episode_steps is None:
            return truncated
        return truncated | (self.core.steps >= self.max_episode_steps)

    @property
    def trajectories(self) -> list[Any]:
        """Each env's current path."""
        return list(self.core.trajectories)

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One rgb_array frame per env (None without ``render_mode``)."""
        self.core.check_started("env.render()")
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        frames = []
        for i, trajectory in enumerate(self.core.trajectories):
            model, data, target, renderer = self._drawing(i)
            mujoco.mj_setState(model, data, self.core.plants.state[i], STATE_SPEC)
            place_for_frame(model, data, target, trajectory)
            frames.append(renderer.render("rgb_array"))
        return tuple(frames)

    # --- each env's generator and spec ----------------------------------------------------------

    @property
    def np_random(self) -> np.random.Generator:
        """The env's generator (Gymnasium's ``VectorEnv.np_random``), the source of every env's own:
        assigning one draws each env's generator anew from it (the module doc)."""
        return VectorEnv.np_random.fget(self)

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        VectorEnv.np_random.fset(self, value)
        self.seed_envs([None] * self.num_envs, redraw=True)

    def seed_envs(self, seeds: Sequence[int | None], ids: Iterable[int] | None = None, redraw: bool = False) -> None:
        """Hand the core the generator of each env i of ``ids`` (None: all): seeded with ``seeds[i]``,
        or, for a None, with a number drawn from ``np_random`` when env i has none yet (or ``redraw``)."""
        for i in range(self.num_envs) if ids is None else ids:
            seed = seeds[i]
            if seed is None:
                if self.core.rngs[i] is not None and not redraw:
                    continue
                seed = int(self.np_random.integers(2**63))
            rng = self.core.rngs[i] = seeding.np_random(seed)[0]
            self._env_seeds[i] = (rng, seed)

    def env_np_random(self, i: int) -> np.random.Generator:
        """Env i's generator (drawn from ``np_random`` now if it has none yet, as a single env's
        ``np_random`` is made when first asked for)."""
        self.seed_envs([None] * self.num_envs, [i])
        return self.core.rngs[i]  # type: ignore[return-value]

    def env_np_random_seed(self, i: int) -> int:
        """Env i's ``np_random_seed`` as a single env reports it: its generator's seed, -1 for a
        generator handed to the core from elsewhere."""
        rng, record = self.env_np_random(i), self._env_seeds[i]
        return record[1] if record is not None and record[0] is rng else -1

    def env_spec(self, i: int) -> EnvSpec | None:
        """Env i's spec as ``gym.make`` gives a single env of env i's arguments (its value of each
        per-env argument, ``max_episode_steps`` as its time limit); None when not made by ``gym.make_vec``."""
        if self.spec is None:
            return None
        vector_only = (*_VECTOR_ARGUMENTS, "max_episode_steps")  # the time limit: a field of the spec, as gym.make's
        kwargs = {key: value for key, value in self.spec.kwargs.items() if key not in vector_only}
        for key in PER_ENV_ARGUMENTS:
            if isinstance(kwargs.get(key), (list, tuple, np.ndarray)):
                kwargs[key] = kwargs[key][i]
        return dataclasses.replace(self.spec, kwargs=kwargs, max_episode_steps=self.max_episode_steps)

    def _drawing(self, i: int) -> tuple[mujoco.MjModel, mujoco.MjData, int, CheckedRenderer]:
        """What draws env i: one renderer per plant (``default``, ``pumasim``), made at the plant's
        first frame with the model of its first env; the envs of one plant differ only in what is
        not drawn (payload, friction, inertia)."""
        plant = self.env_plants[i].plant
        drawing = self._renderers.get(plant)
        if drawing is None:
            model = self.core.models[i]
            data = mujoco.MjData(model)
            renderer = CheckedRenderer(model, data, "side", *self._size)
            drawing = self._renderers[plant] = (model, data, model.body(TARGET_BODY).mocapid[0], renderer)
        return drawing

    def close_extras(self, **kwargs: Any) -> None:
        for *_, renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
        self.core.close()
