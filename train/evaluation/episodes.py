"""Episodes of ``puma-eval``: one (controller, scenario, seed) run, and all of them in one batch.

One episode: ``env = gym.make("PumaTrack-v0", **scenario kwargs)``, ``reset(seed=seed)``, then per
step the controller's torque ``ctrl(info["time"], info["q"], info["dq"])`` as the normalized action
(SAC: ``model.predict(obs, deterministic=True)``) until the env terminates or truncates. The
metrics (``train.evaluation.scorecard``) use the info of every step, not the reset state.

``train.evaluation.batches.evaluate`` plays every (scenario, seed, path) of a run that a
controller plays as one batch (``run_batch``): a ``PumaTrackVectorEnv`` with one env per episode,
each with its own plant (payload, friction, torque noise, ``pumasim``) and path, ending on its own
(autoreset disabled: an ended env costs no physics); the controller or policy is called once per
step on the whole batch. Env i of the batch is the single env reset with its seed, step for step,
so each episode is the one ``run_episode`` runs. ``wall_s`` of an episode is the batch's wall time
(reset and steps, not the env's construction) divided by the batch size.
"""

from __future__ import annotations

import dataclasses
import inspect
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import puma_env
from controllers import make_controller, torques_to_action
from puma_env.sensing import takes_tip
from puma_env.vector import PER_ENV_ARGUMENTS, PumaTrackVectorEnv
from train.evaluation.progress import Progress
from train.evaluation.scenarios import Scenario
from train.evaluation.scorecard import EpisodeLog
from train.evaluation.specs import ControllerSpec, on_model, policy_env_kwargs
from train.evaluation.split import SplitController

Policy = Callable[[np.ndarray, Mapping[str, Any]], np.ndarray]


def env_kwargs(spec: ControllerSpec, scenario: Scenario) -> dict[str, Any]:
    """Scenario kwargs plus the policy's action mode and control rate; the plant is the scenario's."""
    kwargs = scenario.make_kwargs()
    for key, value in policy_env_kwargs(spec).items():
        kwargs.setdefault(key, value)
    return kwargs


def tip_keywords(ctrl: Any, tracker: bool) -> Callable[[Mapping[str, Any]], dict[str, Any]]:
    """What a controller is handed beside t, q, dq: with a tracker (``sensors="encoders+tracker"``)
    the measured tip pose and velocity, to a controller whose call takes them (``takes_tip``)."""
    if not (tracker and takes_tip(ctrl)):
        return lambda info: {}
    return lambda info: {"tip_pose": info["x_measured"], "tip_velocity": info["dx_measured"]}


def _analytic_policy(ctrl: Any, limits: np.ndarray, tracker: bool = False, batch_of_one: bool = False) -> Policy:
    """The single env's action from ``ctrl``'s torque; ``batch_of_one``: ``ctrl`` is handed the
    protocol's batch, t (1,), q (1, 3), ... (a user's controller need take no single env's values)."""
    tip = tip_keywords(ctrl, tracker)

    def act(obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        given = {"t": info["time"], "q": info["q"], "dq": info["dq"], **tip(info)}
        if batch_of_one:
            given = {key: np.asarray(value)[None] for key, value in given.items()}
        tau = ctrl(given.pop("t"), given.pop("q"), given.pop("dq"), **given)
        return torques_to_action(np.asarray(tau)[0] if batch_of_one else tau, limits)

    return act


def _policy_of(model: Any) -> Policy:
    def act(obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        return model.predict(obs, deterministic=True)[0]

    return act


# The info keys an episode's log keeps, step by step.
LOGGED = ("time", "q", "dq", "x", "x_desired", "torque", "saturated", "position_error", "orientation_error")


def run_episode(
    spec: ControllerSpec,
    scenario: Scenario,
    seed: int,
    model: Any = None,
    controller: Any = None,
    frames: list[np.ndarray] | None = None,
    frame_every: int = 4,
    frame_size: tuple[int, int] | None = None,
    progress: Progress | None = None,
) -> EpisodeLog:
    """One episode of ``spec`` on ``scenario`` in a single env. ``model``: the loaded SAC model of
    a SAC spec; ``controller``: one to use instead of the spec's (e.g. with other gains); ``frames``:
    rgb_array frames of every ``frame_every``-th step (and the reset) are appended to it, when given,
    ``frame_size`` (width, height) pixels (default: the env's)."""
    kwargs = env_kwargs(spec, scenario)
    if frames is not None:
        kwargs["render_mode"] = "rgb_array"
        if frame_size is not None:
            kwargs.update(width=frame_size[0], height=frame_size[1])
    env = gym.make(puma_env.ENV_ID, **kwargs)
    if frames is not None:
        # No multisampling: 3x faster with software OpenGL (EGL on llvmpipe), before the first render.
        env.unwrapped.model.vis.quality.offsamples = 0
    try:
        if spec.kind == "learned" and model is None:
            raise ValueError(f"controller {spec.name!r} is a learned policy: pass its loaded model")
        ctrl = build_controller(spec, controller)
        start = time.perf_counter()  # the episode: reset, controller reset, steps
        obs, info = env.reset(seed=int(seed))
        if ctrl is None:
            act = _policy_of(model)
        else:
            user = spec.kind == "user"  # the protocol's batch of one, its list of paths
            ctrl.reset([env.unwrapped.trajectory] if user else env.unwrapped.trajectory)
            act = _analytic_policy(ctrl, env.unwrapped.torque_limits, env.unwrapped.options.tracker, batch_of_one=user)
        if frames is not None:
            frames.append(env.render())
        if progress is not None:
            progress.set_total(env.unwrapped.core.max_steps.item(0))
        steps: dict[str, list[Any]] = {k: [] for k in LOGGED}
        rewards: list[float] = []
        terminated = truncated = False
        fallbacks = 0 if hasattr(ctrl, "fallback") else None
        while not (terminated or truncated):
            obs, reward, terminated, truncated, info = env.step(act(obs, info))
            if fallbacks is not None:
                fallbacks += int(np.any(ctrl.fallback))
            for k in LOGGED:
                steps[k].append(info[k])
            rewards.append(reward)
            if frames is not None and len(rewards) % frame_every == 0:
                frames.append(env.render())
            if progress is not None:
                progress.set(len(rewards))
        wall = time.perf_counter() - start
    finally:
        env.close()
    logged = {key: np.array(steps[key]) for key in LOGGED if key not in ("time", "saturated")}
    return EpisodeLog(
        controller=spec.name, scenario=scenario.name, seed=int(seed), t=np.array(steps["time"]),
        saturated=np.array(steps["saturated"], dtype=bool), reward=np.array(rewards), **logged,
        terminated=bool(terminated), termination_reason=info.get("termination_reason"), wall_s=wall,
        fallbacks=fallbacks,
    )  # fmt: skip


# The env arguments that may differ from env to env of one batch (``PumaTrackVectorEnv``).
PER_ENV_KEYS = PER_ENV_ARGUMENTS  # the vector env's arguments that take one value per env
PER_ENV_DEFAULTS = {k: inspect.signature(PumaTrackVectorEnv).parameters[k].default for k in PER_ENV_KEYS}


@dataclass(frozen=True)
class Run:
    """One episode of a batch: a scenario (for a path set, one path of it as the scenario's
    trajectory) reset with ``seed``; the log carries the scenario's name."""

    scenario: Scenario
    seed: int

    def shared_kwargs(self) -> tuple[tuple[str, str], ...]:
        """The scenario's env arguments that all envs of a batch must share (as a hashable key)."""
        return tuple(sorted((k, repr(v)) for k, v in self.scenario.env_kwargs.items() if k not in PER_ENV_KEYS))


def build_controller(spec: ControllerSpec, controller: Any = None) -> Any:
    """The controller object of an analytic or user spec (``controller`` when given), None for SAC."""
    if controller is not None:
        return controller
    if spec.kind == "analytic":
        name, model = on_model(spec.name)
        return make_controller(name, model=model)  # type: ignore[arg-type]
    if spec.kind == "user":
        return spec.build()
    return None


def batch_env(spec: ControllerSpec, runs: Sequence[Run]) -> PumaTrackVectorEnv:
    """The vector env of ``runs`` for ``spec``: env i on run i's plant and path, autoreset off (an
    ended env is frozen). The runs' scenarios may differ only in ``PER_ENV_KEYS``."""
    if len({run.shared_kwargs() for run in runs}) > 1:
        raise ValueError("the runs of one batch may differ only in " + ", ".join(PER_ENV_KEYS))
    kwargs = env_kwargs(spec, runs[0].scenario)
    for key in PER_ENV_KEYS:
        kwargs[key] = [run.scenario.env_kwargs.get(key, PER_ENV_DEFAULTS[key]) for run in runs]
    return PumaTrackVectorEnv(num_envs=len(runs), autoreset_mode="disabled", **kwargs)


def run_batch(
    spec: ControllerSpec,
    runs: Sequence[Run],
    model: Any = None,
    controller: Any = None,
    progress: Progress | None = None,
) -> list[EpisodeLog]:
    """Every run of ``runs`` as one env of one ``PumaTrackVectorEnv``, stepped together; returns
    their logs in order. Each env has its own plant and path and ends on its own: an ended env is
    frozen (no physics) until the last one ends. The controller (or the SAC ``model``) is called
    once per step for the whole batch. The runs' scenarios may differ only in ``PER_ENV_KEYS``."""
    if spec.kind == "learned" and model is None:
        raise ValueError(f"controller {spec.name!r} is a learned policy: pass its loaded model")
    venv = batch_env(spec, runs)
    n = venv.num_envs
    try:
        ctrl = build_controller(spec, controller)
        start = time.perf_counter()
        obs, info = venv.reset(seed=[run.seed for run in runs])
        if ctrl is not None:
            ctrl.reset([venv.core.followed(i) for i in range(n)])  # looked up, not sampled, each step
        act = _policy_of(model) if ctrl is None else _analytic_policy(ctrl, venv.torque_limits, venv.options.tracker)
        horizon = int(venv.core.max_steps.max())  # no episode runs longer than its path
        steps = {k: np.zeros((horizon, n, *np.shape(info[k])[1:]), dtype=info[k].dtype) for k in LOGGED}
        rewards = np.zeros((horizon, n))
        length = np.zeros(n, dtype=np.int64)
        terminated = np.zeros(n, dtype=bool)
        reason = np.full(n, None, dtype=object)
        if progress is not None:
            progress.set_total(horizon)
        k = 0
        fallbacks = np.zeros(n, dtype=np.int64) if hasattr(ctrl, "fallback") else None
        while not length.all():
            action = act(obs, info)
            if fallbacks is not None:  # the solver's fallbacks of the envs still running
                fallbacks += np.asarray(ctrl.fallback, dtype=bool).reshape(n) & (length == 0)
            obs, reward, term, trunc, info = venv.step(action)
            for key in LOGGED:
                steps[key][k] = info[key]
            rewards[k] = reward
            k += 1
            ended = (term | trunc) & (length == 0)
            length[ended] = k
            terminated[ended], reason[ended] = term[ended], info["termination_reason"][ended]
            if progress is not None:
                progress.set(k)
        wall = (time.perf_counter() - start) / n
    finally:
        venv.close()
    logs = []
    for i, run in enumerate(runs):
        m = int(length[i])
        logged = {key: steps[key][:m, i] for key in LOGGED if key not in ("time", "saturated")}
        logs.append(
            EpisodeLog(
                controller=spec.name, scenario=run.scenario.name, seed=run.seed, t=steps["time"][:m, i],
                saturated=steps["saturated"][:m, i].astype(bool), reward=rewards[:m, i], **logged,
                terminated=bool(terminated[i]), termination_reason=reason[i], wall_s=wall,
                fallbacks=None if fallbacks is None else int(fallbacks[i]),
            )
        )  # fmt: skip
    return logs


def scenario_runs(scenarios: Sequence[Scenario], seeds: Sequence[int]) -> list[tuple[int, int | None, Run]]:
    """(scenario index, path index or None, run) of every episode of ``scenarios`` x ``seeds``."""
    out = []
    for k, scenario in enumerate(scenarios):
        paths = scenario.path_scenarios()
        for seed in seeds:
            if paths:
                out += [(k, p, Run(path, int(seed))) for p, path in enumerate(paths)]
            else:
                out.append((k, None, Run(scenario, int(seed))))
    return out


def batch_jobs(specs: Sequence[ControllerSpec], runs: Sequence[Run]) -> list[tuple[list[ControllerSpec], list[int]]]:
    """The batches ``evaluate`` plays: per group of controllers (``controller_groups``) and per group
    of ``runs`` whose shared env arguments agree, the indices of those runs the group plays
    (``ControllerSpec.plays``); a group that plays none of them has no batch there."""
    by_kwargs: dict[tuple[tuple[str, str], ...], list[int]] = {}
    for index, run in enumerate(runs):
        by_kwargs.setdefault(run.shared_kwargs(), []).append(index)
    return [
        (group, played)
        for group in controller_groups(specs)
        for indices in by_kwargs.values()
        if (played := [i for i in indices if group[0].plays(runs[i].scenario.base_name)])
    ]


def controller_groups(specs: Sequence[ControllerSpec]) -> list[list[ControllerSpec]]:
    """The specs that step in one batch: every analytic and user controller acts on the same env
    (torque mode, the scenario's settings), so they share one; each learned policy has its own."""
    groups: dict[tuple[str, ...] | None, list[ControllerSpec]] = {}
    for spec in specs:  # those that play only some scenarios step apart
        if spec.kind != "learned":
            groups.setdefault(spec.only_scenarios, []).append(spec)
    return list(groups.values()) + [[s] for s in specs if s.kind == "learned"]


def play(
    group: Sequence[ControllerSpec], runs: Sequence[Run], model: Any = None, progress: Progress | None = None
) -> dict[str, list[EpisodeLog]]:
    """Every run of ``runs`` for every controller of ``group``, in one batch (``controller_groups``):
    the logs per controller name, in the order of ``runs``."""
    if len(group) == 1:
        return {group[0].name: run_batch(group[0], runs, model, progress=progress)}
    n = len(runs)
    parts = [build_controller(spec) for spec in group]
    split = SplitController(parts, [range(k * n, (k + 1) * n) for k in range(len(group))])
    played = run_batch(group[0], [*runs] * len(group), controller=split, progress=progress)
    counted = [hasattr(part, "fallback") for part in parts]  # None for a controller without a solver
    return {
        spec.name: [
            dataclasses.replace(log, controller=spec.name, fallbacks=log.fallbacks if counted[k] else None)
            for log in played[k * n : (k + 1) * n]
        ]
        for k, spec in enumerate(group)
    }
