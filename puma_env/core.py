"""The tracking task over a batch of N plants: actions in; observations, rewards, flags, info out.

Everything is an array with a leading env axis. ``PumaTrackEnv`` is this core with N = 1,
``PumaTrackVectorEnv`` and ``PumaTrackSB3VecEnv`` are its batch faces; each face owns the
autoreset rule its API prescribes and hands the core one NumPy generator per env (``rngs``, None
until then), drawn from the face's own; an env steps only after its first reset.

Per episode and env, in this order, from the env's generator: the path (a sampled task), the
payload draw, the friction draw (each when its range is set), the start perturbation (six
uniforms: q, then dq); per step the torque noise (3 normals), then the observation noise (one
normal per entry), each when its scale is > 0.
The desired states of an episode are sampled once, at the control instants (the physics times
MuJoCo reaches, summed the same way), so a step looks them up for all envs at once.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from gymnasium.error import ResetNeeded

from puma_env import kinematics
from puma_env.batch import PlantBatch
from puma_env.observation import OBS_SIZE, observe, observe_integral
from puma_env.options import EnvOptions
from puma_env.plants import PlantSet
from puma_env.rewards import REWARD_TERMS, reward_terms
from puma_env.sensing import Sensing
from puma_env.trajectories.sampler import PathSampler
from puma_env.trajectories.tabulated import TabulatedTrajectory
from puma_env.validation import check_actions, check_real_array, env_suffix

Info = dict[str, np.ndarray]


@dataclass(frozen=True)
class EpisodePlan:
    """A trajectory prepared for episodes: its desired states at the control instants 0 .. K+1
    (K = ``max_steps``; instant K+1 lies past the end, where the trajectory holds its end point at
    rest, so it stands for every later instant)."""

    trajectory: Any
    desired: np.ndarray  # (K + 2, 9): x_d, dx_d, ddx_d
    times: np.ndarray  # (K + 2,) the control instants [s], as the physics clock reaches them
    max_steps: int
    duration: float  # s


class TrackingCore:
    """N envs tracking their trajectories (see the module doc).

    Args:
        options: the validated arguments.
        tasks: per env a task-space trajectory, or a ``PathSampler`` that draws the env's path at
            every reset (the same object may repeat). Before the first reset a sampled env holds
            the sampler's draw from ``default_rng(0)``.
        plants: the compiled plants (``PlantSet``); each env has a model of its own when randomized.
        frame_skip: physics steps per control step.
        single: True for the single env's face: the residual controller is called with one
            env's float t and (3,) q, dq, and reset with one trajectory.
    """

    def __init__(
        self,
        options: EnvOptions,
        tasks: Sequence[Any],
        plants: PlantSet,
        frame_skip: int,
        single: bool = False,
        nthread: int | None = None,
    ) -> None:
        n = len(tasks)
        if len(plants.models) != n:
            raise ValueError(f"got {n} tasks for {len(plants.models)} plants")
        self.options = options
        self.num_envs = n
        self.single = single
        self.plant_set = plants
        self.plants = PlantBatch(plants.models, frame_skip, nthread)
        self.dt = frame_skip * self.plants.timestep
        self.torque_limits = plants.torque_limits
        self._noise_scale = plants.torque_noise_scale  # per env
        self.samplers = [task if isinstance(task, PathSampler) else None for task in tasks]
        first = {id(s): s(np.random.default_rng(0)) for s in self.samplers if s is not None}
        self.trajectories = [task if s is None else first[id(s)] for task, s in zip(tasks, self.samplers, strict=True)]
        # Desired states: one table per fixed path (planned once), plus one per env with a sampled task.
        fixed = list({id(t): t for t, s in zip(tasks, self.samplers, strict=True) if s is None}.values())
        slot_of = {id(t): k for k, t in enumerate(fixed)}  # by env index below: a copy's paths have new ids
        self._fixed_of = [slot_of[id(t)] if s is None else None for t, s in zip(tasks, self.samplers, strict=True)]
        self._plans: list[EpisodePlan | None] = [self.plan(t) for t in fixed]
        self._plans += [None] * (n if any(s is not None for s in self.samplers) else 0)
        self._tables = np.zeros((len(self._plans), 2, 9))
        for k, plan in enumerate(self._plans[: len(fixed)]):
            self._write_table(k, plan.desired)  # type: ignore[union-attr]
        self._slot = np.zeros(n, dtype=np.intp)  # env i's table
        self._followed: dict[int, tuple[EpisodePlan, TabulatedTrajectory]] = {}  # slot -> its plan, tabulated
        self.rngs: list[np.random.Generator | None] = [None] * n  # each face hands in env i's before its reset
        self.started = np.zeros(n, dtype=bool)  # env i has been reset
        self.steps = np.zeros(n, dtype=np.int64)
        self.max_steps = np.zeros(n, dtype=np.int64)
        self.duration = np.ones(n)
        self.payload = plants.payload.copy()
        self.friction_scale = plants.friction_scale.copy()
        self.inertia_scale = np.ones(n)
        self._all = np.arange(n)
        self.previous_action = np.zeros((n, 3))  # the clipped action of the last step, 0 after a reset
        # The pose error summed over the episode's steps times dt [m s, rad s], 0 after a reset.
        self.error_integral = np.zeros((n, 3))
        self.obs_size = OBS_SIZE + 3 * (int(options.observe_previous_action) + int(options.observe_error_integral))
        self._last_obs = np.zeros((n, self.obs_size))
        self._last_info: Info = {}
        self._last_flags = (np.zeros(n, dtype=bool), np.zeros(n, dtype=bool))  # terminated, truncated
        self.sensing = Sensing(options.tracker, options.robot_model, plants)  # what the robot measures

    @property
    def models(self) -> list[mujoco.MjModel]:
        return self.plants.models

    # --- episodes -----------------------------------------------------------------------------

    def plan(self, trajectory: Any) -> EpisodePlan:
        """Sample ``trajectory`` at this batch's control instants."""
        duration = float(trajectory.duration)
        max_steps = round(duration / self.dt)
        skip = self.plants.frame_skip
        physics_times = np.add.accumulate(np.full((max_steps + 1) * skip, self.plants.timestep))
        times = np.concatenate(([0.0], physics_times[skip - 1 :: skip]))
        p, v, a = (np.asarray(s, dtype=np.float64) for s in trajectory.sample(times))
        desired = np.concatenate((p, v, a), axis=1)
        return EpisodePlan(trajectory, desired, times, max_steps, duration)

    def _episode_plan(self, i: int) -> EpisodePlan:
        """Env i's plan for the episode starting now; points env i at its table."""
        slot = self._fixed_of[i]
        if slot is None:  # a sampled path: plan it into env i's own table, after the fixed ones
            slot = len(self._plans) - self.num_envs + i
            self._plans[slot] = self.plan(self.trajectories[i])
            self._write_table(slot, self._plans[slot].desired)  # type: ignore[union-attr]
        self._slot[i] = slot
        return self._plans[slot]  # type: ignore[return-value]

    def _write_table(self, slot: int, desired: np.ndarray) -> None:
        """Table ``slot`` of the (S, L, 9) tables, padded with its last instant (the end point at rest)."""
        length = self._tables.shape[1]
        if desired.shape[0] > length:  # a longer episode: pad every table to the new length
            pad = np.repeat(self._tables[:, -1:], desired.shape[0] - length, axis=1)
            self._tables = np.concatenate((self._tables, pad), axis=1)
        self._tables[slot, : desired.shape[0]] = desired
        self._tables[slot, desired.shape[0] :] = desired[-1]

    def reset(self, env_ids: np.ndarray | None = None) -> tuple[np.ndarray, Info]:
        """Start new episodes in ``env_ids`` (None: all); returns their observations and info."""
        ids = self._all if env_ids is None else np.asarray(env_ids, dtype=np.intp)
        if any(self.rngs[i] is None for i in ids.tolist()):  # a sampler would draw unseeded paths from None
            raise ValueError("the core resets an env only with a generator its face handed in (rngs)")
        self._start_episodes(ids, whole_batch=env_ids is None)
        self.started[ids] = True
        k = len(ids)
        zeros = np.zeros((k, 3))
        no_flags = np.zeros((k, 3), dtype=bool)
        obs, info, _ = self._observe(ids, zeros, zeros.copy(), no_flags, np.zeros(k, np.int64), np.ones(k, bool))
        for name in REWARD_TERMS:  # no step taken, no reward earned
            info[name][:] = 0.0
        info["termination_reason"] = np.full(k, None, dtype=object)
        self._remember(ids, obs, info)
        return obs, info

    def _start_episodes(self, ids: np.ndarray, whole_batch: bool) -> None:
        """The episode draws, plans and start states of envs ``ids``; the residual controller restarts them."""
        opts = self.options
        qpos, qvel = np.zeros((len(ids), 3)), np.zeros((len(ids), 3))
        for row, i in enumerate(ids.tolist()):
            rng, sampler = self.rngs[i], self.samplers[i]
            if sampler is not None:
                self.trajectories[i] = sampler(rng)
            ranges = (opts.payload_range, opts.friction_scale_range, opts.inertia_scale_range)
            for name, value in self.plant_set.randomize(i, rng, *ranges).items():
                getattr(self, name)[i] = value
            plan = self._episode_plan(i)
            self.max_steps[i], self.duration[i] = plan.max_steps, plan.duration
            noise = opts.reset_noise_scale
            perturbation = rng.uniform(-noise, noise, 6)  # q, then dq
            geometry = self.plant_set.geometries[self.plant_set.geometry_of[i]]
            # The start: the first pose by elbow-down inverse kinematics on this env's geometry.
            q0 = kinematics.inverse(plan.desired[0, :3], elbow="down", lengths=geometry.lengths) - geometry.offsets
            qpos[row] = q0 + perturbation[:3]
            qvel[row] = perturbation[3:]
        self.plants.reset_rows(ids, qpos, qvel)
        self.steps[ids] = 0
        self.previous_action[ids] = 0.0
        self.error_integral[ids] = 0.0
        controller = opts.residual_controller
        if controller is not None:
            if self.single:
                controller.reset(self.followed(0))
            elif whole_batch:
                controller.reset([self.followed(i) for i in range(self.num_envs)], None)
            else:
                controller.reset([self.followed(i) for i in ids.tolist()], ids)

    def followed(self, i: int) -> TabulatedTrajectory:
        """Env i's path with its samples at this episode's control instants (its plan): a
        controller stepping with the env looks them up instead of sampling the path each step.
        Envs on one plan share one object, made once per plan."""
        slot = int(self._slot[i])
        plan = self._plans[slot]
        made = self._followed.get(slot)
        if made is None or made[0] is not plan:  # a sampled env's slot gets a new plan every episode
            d = plan.desired  # type: ignore[union-attr]
            table = TabulatedTrajectory(plan.trajectory, plan.times, (d[:, 0:3], d[:, 3:6], d[:, 6:9]))  # type: ignore[union-attr]
            made = self._followed[slot] = (plan, table)
        return made[1]

    # --- steps --------------------------------------------------------------------------------

    def step(self, actions: Any, restart: np.ndarray | None = None, frozen: np.ndarray | None = None):
        """One control step of every env (``actions`` (N, 3); the single env's face: its (3,) action).
        ``restart`` (N,) bool: envs that start a new episode instead (Gymnasium's next-step
        autoreset): their actions are checked but not applied, and they report the reset's
        observation and info with reward 0 and both flags False. ``frozen`` (N,) bool: envs that
        do not step at all (an ended episode waiting for its reset): no physics, no draw from their
        generators; they repeat their last observation, info and flags, with reward 0.

        Returns (obs (N, 31), reward (N,), terminated (N,), truncated (N,), info)."""
        n, opts, limits = self.num_envs, self.options, self.torque_limits
        self.check_started()
        given = check_actions(actions, n, self.single)
        action = given.clip(-1.0, 1.0)
        n_clipped = (action != given).sum(axis=1)
        restarting = np.zeros(n, dtype=bool) if restart is None else np.asarray(restart, dtype=bool)
        restarts = restart is not None and bool(restarting.any())
        still = np.zeros(n, dtype=bool) if frozen is None else np.asarray(frozen, dtype=bool)
        freezes = frozen is not None and bool(still.any())
        moving = ~(restarting | still)
        if opts.action_mode == "residual":
            command = self._base_torque() + action * (opts.residual_scale * limits)
        else:
            command = action * limits
        noisy = moving & (self._noise_scale > 0.0)
        if noisy.any():
            command = command + self._normal(np.flatnonzero(noisy), 3, self._noise_scale) * limits
        saturated = np.abs(command) >= limits
        torque = command.clip(-limits, limits)
        unstable = self.plants.step(torque, active=~still if freezes else None)
        self.steps += ~still
        if restarts:  # their states are replaced: they report as after a reset
            ids = np.flatnonzero(restarting)
            self._start_episodes(ids, whole_batch=False)
            action[ids], torque[ids], saturated[ids], n_clipped[ids], unstable[ids] = 0.0, 0.0, False, 0, False
        if freezes:
            action[still] = self.previous_action[still]  # nothing of theirs changes
        obs, info, reward = self._observe(
            slice(None), action, torque, saturated, n_clipped, ~(unstable | still), stepped=moving
        )
        off_track = info["position_error"] > opts.max_position_error
        truncated = self.steps >= self.max_steps
        if restarts:
            off_track &= ~restarting
            truncated &= ~restarting
        terminated = off_track | unstable
        truncated &= ~terminated
        if unstable.any():  # end those episodes on their last finite observation
            obs[unstable] = self._last_obs[unstable]
            for key, value in self._last_info.items():
                if key not in ("torque", "saturated", "termination_reason"):
                    info[key][unstable] = value[unstable]
        reason = np.full(n, None, dtype=object)
        reason[off_track] = "position_error"
        reason[unstable] = "unstable"
        info["termination_reason"] = reason
        if freezes:  # what they last reported
            obs[still] = self._last_obs[still]
            terminated[still], truncated[still] = self._last_flags[0][still], self._last_flags[1][still]
            for key, value in self._last_info.items():
                info[key][still] = value[still]
        unearned = restarting | unstable | still  # nothing earned there: reward 0, and each of its terms
        if unearned.any():
            reward[unearned] = 0.0
            for name in REWARD_TERMS:
                info[name][unearned] = 0.0
        self._last_obs, self._last_info = obs, info  # the faces hand out copies
        self._last_flags = (terminated.copy(), truncated.copy())
        return obs, reward, terminated, truncated, info

    def check_started(self, call: str = "env.step()") -> None:
        """Gymnasium's ``ResetNeeded`` (as its ``OrderEnforcing`` words it) unless every env has been reset."""
        if not self.started.all():
            never = ", ".join(map(str, np.flatnonzero(~self.started).tolist()))
            which = "" if self.single or not self.started.any() else f" (never reset: env {never})"
            raise ResetNeeded(f"Cannot call {call} before calling env.reset(){which}")

    def _base_torque(self) -> np.ndarray:
        """The residual controller's torque (N, 3) [Nm] at the current states."""
        plants, controller = self.plants, self.options.residual_controller
        assert controller is not None  # guaranteed by EnvOptions for residual mode
        tip = self.sensing.keywords(controller, plants.qpos, plants.qvel, self.single)  # a tracker's tip, else none
        if self.single:
            raw = controller(float(plants.time[0]), plants.qpos[0].copy(), plants.qvel[0].copy(), **tip)
        else:
            raw = controller(plants.time.copy(), plants.qpos.copy(), plants.qvel.copy(), **tip)
        shape, what = ((3,), "3") if self.single else ((self.num_envs, 3), f"({self.num_envs}, 3)")
        try:
            tau = check_real_array("torques", raw)  # not a string, an object or a complex number
        except ValueError:
            raise ValueError(f"residual_controller must return {what} joint torques [Nm], got {raw!r}") from None
        if tau.shape != shape:
            raise ValueError(f"residual_controller must return {what} joint torques [Nm], got shape {tau.shape}")
        tau = tau.reshape(self.num_envs, 3)
        finite = np.isfinite(tau).all(axis=1)
        if not finite.all():
            i = int(np.argmin(finite))
            where = env_suffix(i, self.single)
            raise ValueError(f"residual_controller returned non-finite torques {tau[i].tolist()} [Nm]{where}")
        return tau

    def _normal(self, env_ids: np.ndarray, size: int, scale: float | np.ndarray) -> np.ndarray:
        """(N, size) Gaussian noise of std ``scale`` (one, or one per env), drawn from each listed
        env's generator (zero elsewhere)."""
        out = np.zeros((self.num_envs, size))
        scales = np.broadcast_to(scale, (self.num_envs,))
        for i in env_ids.tolist():
            out[i] = self.rngs[i].normal(0.0, scales[i], size)
        return out

    # --- observation, reward, info --------------------------------------------------------------

    def _observe(self, ids, action, torque, saturated, n_clipped, noisy, stepped: np.ndarray | None = None):
        """(obs, info, reward) of envs ``ids`` (an index array, or ``slice(None)`` for all), the
        other arguments being their rows; the rows where ``noisy`` (bool) is set get observation
        noise. After a step (``stepped``: the bool mask of the rows that stepped, not restarted) the
        pose error enters the error integral; after a reset (None) it does not."""
        plants = self.plants
        q, dq, t = plants.qpos[ids].copy(), plants.qvel[ids].copy(), plants.time[ids].copy()
        desired = self._tables[self._slot[ids], np.minimum(self.steps[ids], self._tables.shape[1] - 1)]
        tracking = self.plant_set.track(ids, q, dq, desired)  # the true tip: rewards, scores, termination
        seen = self.sensing.view(tracking, q, dq, desired)  # what the robot measures
        if stepped is not None:
            self.error_integral[ids] += seen.pose_error * self.dt * stepped[:, None]
        time_left = np.maximum(1.0 - t / self.duration[ids], 0.0)
        obs = observe(q, dq, desired, seen, time_left, self.options.error_observation_gain)
        if self.options.observe_previous_action:
            obs = np.concatenate((obs, action), axis=1)
        if self.options.observe_error_integral:
            obs = np.concatenate((obs, observe_integral(self.error_integral[ids])), axis=1)
        scale = self.options.observation_noise_scale
        if scale > 0.0:
            for row in np.flatnonzero(noisy).tolist():
                env = row if isinstance(ids, slice) else int(ids[row])
                obs[row] += self.rngs[env].normal(0.0, scale, self.obs_size)
        weights, previous = self.options.reward_weights, self.previous_action[ids]
        terms = reward_terms(weights, tracking.position_error, tracking.orientation_error, action, previous)
        self.previous_action[ids] = action
        reward = terms[REWARD_TERMS[0]].copy()
        for name in REWARD_TERMS[1:]:
            reward += terms[name]
        info: Info = {
            "time": t,
            "q": q,
            "dq": dq,
            "x": tracking.x,
            "x_measured": seen.x.copy() if seen is tracking else seen.x,
            "dx_measured": seen.dx,
            "x_desired": desired[:, :3].copy(),
            "position_error": tracking.position_error,
            "orientation_error": tracking.orientation_error,
            "torque": torque,
            "saturated": saturated,
            "clipped_actions": n_clipped,
            **terms,
            "payload": self.payload[ids].copy(),
            "friction_scale": self.friction_scale[ids].copy(),
            "inertia_scale": self.inertia_scale[ids].copy(),
        }
        return obs, info, reward

    def _remember(self, ids: np.ndarray, obs: np.ndarray, info: Info) -> None:
        """Keep the rows ``ids`` of what was returned (for an unstable or a frozen next step)."""
        self._last_flags[0][ids], self._last_flags[1][ids] = False, False
        if len(ids) == self.num_envs and np.array_equal(ids, self._all):
            self._last_obs, self._last_info = obs, info  # the faces hand out copies
            return
        self._last_obs[ids] = obs
        if not self._last_info:  # a partial reset before any full one
            self._last_info = {k: np.zeros((self.num_envs, *v.shape[1:]), v.dtype) for k, v in info.items()}
        for key, value in info.items():
            self._last_info[key][ids] = value

    def latest(self) -> tuple[np.ndarray, Info]:
        """Copies of the last observation and info of every env (what each last returned)."""
        return self._last_obs.copy(), {key: value.copy() for key, value in self._last_info.items()}

    def close(self) -> None:
        self.plants.close()
