"""Episodes of ``puma-eval``: one (controller, scenario, seed) run, and all of them.

One episode: ``env = gym.make("PumaTrack-v0", **scenario kwargs)``, ``reset(seed=seed)``, then per
step the controller's torque ``ctrl(info["time"], info["q"], info["dq"])`` as the normalized action
(SAC: ``model.predict(obs, deterministic=True)``) until the env terminates or truncates. The
metrics (``train.evaluation.scorecard``) use the info of every step, not the reset state; ``wall_s`` times
reset and steps (not the env's construction).

``evaluate`` runs all seeds of a scenario, and every path of a path set, as one batch
(``run_batch``: a ``PumaTrackVectorEnv`` with one env per (seed, path), the controller or policy
called once per step on the whole batch). Env i of the batch is the single env reset with its
seed, step for step, so each episode is the one ``run_episode`` runs; an episode's ``wall_s`` is
the batch's wall time divided by the batch size.
"""

from __future__ import annotations

import importlib.util
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

import puma_env
from controllers import make_controller, torques_to_action
from puma_env.vector import PumaTrackVectorEnv
from train.evaluation.scenarios import Scenario
from train.evaluation.scorecard import EpisodeLog, episode_record, path_set_record
from train.evaluation.specs import ControllerSpec, load_sac

Policy = Callable[[np.ndarray, Mapping[str, Any]], np.ndarray]


def env_kwargs(spec: ControllerSpec, scenario: Scenario) -> dict[str, Any]:
    """Scenario kwargs plus the policy's action mode and control rate; the plant is the scenario's."""
    kwargs = scenario.make_kwargs()
    overrides = dict(spec.env_overrides)
    base = overrides.pop("residual_controller", None)
    if overrides.get("action_mode") == "residual":
        overrides["residual_controller"] = make_controller(base or "osc")
    for key, value in overrides.items():
        kwargs.setdefault(key, value)
    return kwargs


def _analytic_policy(ctrl: Any, limits: np.ndarray) -> Policy:
    def act(obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        return torques_to_action(ctrl(info["time"], info["q"], info["dq"]), limits)

    return act


def _sac_policy(model: Any) -> Policy:
    def act(obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        return model.predict(obs, deterministic=True)[0]

    return act


def run_episode(
    spec: ControllerSpec,
    scenario: Scenario,
    seed: int,
    model: Any = None,
    controller: Any = None,
    frames: list[np.ndarray] | None = None,
    frame_every: int = 4,
    frame_size: tuple[int, int] | None = None,
) -> EpisodeLog:
    """One episode of ``spec`` on ``scenario``. ``model``: the loaded SAC model of a SAC spec;
    ``controller``: an analytic controller to use instead of ``make_controller(spec.name)``
    (e.g. with other gains); ``frames``: when given, rgb_array frames of every ``frame_every``-th
    step (and the reset state) are appended to it, ``frame_size`` (width, height) pixels (default:
    the env's)."""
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
        if spec.kind == "sac" and model is None:
            raise ValueError(f"controller {spec.name!r} is a SAC policy: pass its loaded model")
        ctrl = None
        if spec.kind == "analytic":
            ctrl = controller if controller is not None else make_controller(spec.name)
        start = time.perf_counter()  # the episode: reset, controller reset, steps
        obs, info = env.reset(seed=int(seed))
        if ctrl is None:
            act = _sac_policy(model)
        else:
            ctrl.reset(env.unwrapped.trajectory)
            act = _analytic_policy(ctrl, env.unwrapped.torque_limits)
        if frames is not None:
            frames.append(env.render())
        keys = ("time", "q", "dq", "x", "x_desired", "torque", "saturated", "position_error", "orientation_error")
        steps: dict[str, list[Any]] = {k: [] for k in keys}
        rewards: list[float] = []
        terminated = truncated = False
        while not (terminated or truncated):
            obs, reward, terminated, truncated, info = env.step(act(obs, info))
            for k in keys:
                steps[k].append(info[k])
            rewards.append(reward)
            if frames is not None and len(rewards) % frame_every == 0:
                frames.append(env.render())
        wall = time.perf_counter() - start
    finally:
        env.close()
    return EpisodeLog(
        controller=spec.name,
        scenario=scenario.name,
        seed=int(seed),
        t=np.array(steps["time"]),
        q=np.array(steps["q"]),
        dq=np.array(steps["dq"]),
        x=np.array(steps["x"]),
        x_desired=np.array(steps["x_desired"]),
        torque=np.array(steps["torque"]),
        saturated=np.array(steps["saturated"], dtype=bool),
        position_error=np.array(steps["position_error"]),
        orientation_error=np.array(steps["orientation_error"]),
        reward=np.array(rewards),
        terminated=bool(terminated),
        termination_reason=info.get("termination_reason"),
        wall_s=wall,
    )


_LOGGED = ("time", "q", "dq", "x", "x_desired", "torque", "saturated", "position_error", "orientation_error")


def run_batch(spec: ControllerSpec, scenarios: Sequence[Scenario], seeds: Sequence[int], model: Any = None):
    """One episode per (scenario, seed), all in one vector env; ``scenarios`` differ in their
    trajectory only (a scenario's paths). Returns ``logs[k][j]``: scenario k, seed seeds[j]."""
    if spec.kind == "sac" and model is None:
        raise ValueError(f"controller {spec.name!r} is a SAC policy: pass its loaded model")
    pairs = [(scenario, int(seed)) for scenario in scenarios for seed in seeds]
    kwargs = env_kwargs(spec, scenarios[0])
    kwargs["trajectory"] = [scenario.env_kwargs.get("trajectory", "blended_circles") for scenario, _ in pairs]
    venv = PumaTrackVectorEnv(num_envs=len(pairs), **kwargs)
    n = venv.num_envs
    try:
        ctrl = make_controller(spec.name) if spec.kind == "analytic" else None
        start = time.perf_counter()
        obs, info = venv.reset(seed=[seed for _, seed in pairs])
        if ctrl is not None:
            ctrl.reset(venv.trajectories)
        steps: dict[str, list[np.ndarray]] = {k: [] for k in _LOGGED}
        rewards: list[np.ndarray] = []
        length = np.zeros(n, dtype=np.int64)
        terminated = np.zeros(n, dtype=bool)
        reason = np.full(n, None, dtype=object)
        while not length.all():
            if ctrl is not None:
                action = torques_to_action(ctrl(info["time"], info["q"], info["dq"]), venv.torque_limits)
            else:
                action = model.predict(obs, deterministic=True)[0]
            obs, reward, term, trunc, info = venv.step(action)
            for k in _LOGGED:
                steps[k].append(info[k])
            rewards.append(reward)
            ended = (term | trunc) & (length == 0)
            length[ended] = len(rewards)
            terminated[ended], reason[ended] = term[ended], info["termination_reason"][ended]
        wall = (time.perf_counter() - start) / n
    finally:
        venv.close()
    arrays = {k: np.stack(v, axis=1) for k, v in steps.items()}  # (n, steps, ...)
    reward_array = np.stack(rewards, axis=1)
    logs = []
    for i, (scenario, seed) in enumerate(pairs):
        m = int(length[i])
        logs.append(
            EpisodeLog(
                controller=spec.name, scenario=scenario.name, seed=seed, t=arrays["time"][i, :m],
                q=arrays["q"][i, :m], dq=arrays["dq"][i, :m], x=arrays["x"][i, :m],
                x_desired=arrays["x_desired"][i, :m], torque=arrays["torque"][i, :m],
                saturated=arrays["saturated"][i, :m].astype(bool), position_error=arrays["position_error"][i, :m],
                orientation_error=arrays["orientation_error"][i, :m], reward=reward_array[i, :m],
                terminated=bool(terminated[i]), termination_reason=reason[i], wall_s=wall,
            )
        )  # fmt: skip
    return [logs[k * len(seeds) : (k + 1) * len(seeds)] for k in range(len(scenarios))]


class _Progress:
    """tqdm on stderr when importable (shown after 2 s), else a plain line per run after 2 s."""

    def __init__(self, total: int, quiet: bool) -> None:
        self.total, self.done, self.start, self.quiet = total, 0, time.perf_counter(), quiet
        self._bar = None
        if not quiet and importlib.util.find_spec("tqdm") is not None:
            from tqdm import tqdm

            self._bar = tqdm(total=total, unit="run", file=sys.stderr, delay=2.0, leave=False)

    def begin(self, label: str) -> None:
        """Announce the run that starts now."""
        if self._bar is not None:
            self._bar.set_postfix_str(label, refresh=False)  # refresh=True would bypass the 2 s delay
        elif not self.quiet and time.perf_counter() - self.start > 2.0:
            print(f"[{self.done + 1}/{self.total}] {label}", file=sys.stderr)

    def update(self) -> None:
        self.done += 1
        if self._bar is not None:
            self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def evaluate(
    specs: Sequence[ControllerSpec],
    scenarios: Sequence[Scenario],
    seeds: Sequence[int],
    progress: bool = True,
) -> tuple[list[dict[str, Any]], dict[tuple[str, str, int], EpisodeLog]]:
    """Every (controller, scenario, seed) episode, one batch per (controller, scenario): the
    scorecard records and the logs."""
    models = {s.name: load_sac(s) for s in specs if s.kind == "sac"}
    bar = _Progress(len(specs) * len(scenarios) * len(seeds), quiet=not progress)
    records, logs = [], {}
    try:
        for spec in specs:
            for scenario in scenarios:
                bar.begin(f"{spec.name} {scenario.name} seeds {', '.join(str(s) for s in seeds)}")
                paths = scenario.path_scenarios()
                batch = run_batch(spec, paths or (scenario,), seeds, model=models.get(spec.name))
                for j, seed in enumerate(seeds):
                    if paths:  # a path set: one episode per path, one row; the worst path's log kept
                        record = path_set_record([episode_record(path_logs[j]) for path_logs in batch])
                        log = batch[record["worst_path"]][j]
                    else:
                        log = batch[0][j]
                        record = episode_record(log)
                    logs[(spec.name, scenario.name, seed)] = log
                    records.append(record)
                    bar.update()
    finally:
        bar.close()
    return records, logs
