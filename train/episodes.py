"""Episodes of ``puma-eval``: one (controller, scenario, seed) run, and all of them.

One episode: ``env = gym.make("PumaTrack-v0", **scenario kwargs)``, ``reset(seed=seed)``, then per
step the controller's torque ``ctrl(info["time"], info["q"], info["dq"])`` as the normalized action
(SAC: ``model.predict(obs, deterministic=True)``) until the env terminates or truncates. The
metrics (``train.scorecard``) use the info of every step, not the reset state; ``wall_s`` times
reset and steps (not the env's construction).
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
from train.scenarios import Scenario
from train.scorecard import EpisodeLog, episode_record, path_set_record
from train.specs import ControllerSpec, load_sac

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
    """Every (controller, scenario, seed) episode: the scorecard records and the logs."""
    models = {s.name: load_sac(s) for s in specs if s.kind == "sac"}
    bar = _Progress(len(specs) * len(scenarios) * len(seeds), quiet=not progress)
    records, logs = [], {}
    try:
        for spec in specs:
            for scenario in scenarios:
                for seed in seeds:
                    bar.begin(f"{spec.name} {scenario.name} seed {seed}")
                    paths = scenario.path_scenarios()
                    if paths:  # a path set: one episode per path, one row; the worst path's log kept
                        path_logs = [run_episode(spec, p, seed, model=models.get(spec.name)) for p in paths]
                        record = path_set_record([episode_record(log) for log in path_logs])
                        log = path_logs[record["worst_path"]]
                    else:
                        log = run_episode(spec, scenario, seed, model=models.get(spec.name))
                        record = episode_record(log)
                    logs[(spec.name, scenario.name, seed)] = log
                    records.append(record)
                    bar.update()
    finally:
        bar.close()
    return records, logs
