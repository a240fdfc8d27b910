"""Closed-loop baselines: the real-time factor of a full ``nominal`` episode (C4, 20 s simulated)
for OSC and spline-PD, each driven as the controllers package documents::

    obs, info = env.reset(seed=s); ctrl.reset(env.unwrapped.trajectory)
    tau = ctrl(info["time"], info["q"], info["dq"])
    obs, r, term, trunc, info = env.step(torques_to_action(tau, env.unwrapped.torque_limits))

The real-time factor is simulated time over the wall time of reset plus steps (as ``puma-eval``'s
``wall_s``). To say where the time goes, one episode is then replayed piece by piece on its own
recorded inputs: the controller alone on the recorded (t, q, dq), ``torques_to_action`` alone on the
recorded torques, ``env.step`` alone on the recorded actions (the same seed, so the same episode),
and ``mj_step`` alone on the recorded controls.

``trajectory_sample_us``: one scalar ``trajectory.sample(t)`` per preset, the call a single-env
controller makes every step (part of its controller call), in microseconds.
"""

from __future__ import annotations

import math
import time
from typing import Any

import gymnasium as gym
import numpy as np

import puma_env
from benchmarks.config import BenchConfig
from benchmarks.physics import PhysicsState, _replay_block, _Segment
from benchmarks.timing import interleaved, median_rate
from controllers import make_controller, torques_to_action
from puma_env.trajectories import JOINT_PRESET_NAMES, PRESET_NAMES, preset
from train.evaluation.scenarios import SCENARIOS

CONTROLLERS = ("osc", "spline_pd")
SCENARIO = "nominal"


def _episode(env: gym.Env, ctrl: Any, seed: int, record: bool) -> dict[str, Any]:
    limits = env.unwrapped.torque_limits
    t0 = time.perf_counter()
    _, info = env.reset(seed=seed)
    ctrl.reset(env.unwrapped.trajectory)
    states, taus, actions, controls, errors = [], [], [], [], []
    start = PhysicsState(env.unwrapped.model, env.unwrapped.data) if record else None
    while True:
        if record:
            states.append((info["time"], info["q"], info["dq"]))
        tau = ctrl(info["time"], info["q"], info["dq"])
        action = torques_to_action(tau, limits)
        _, _, terminated, truncated, info = env.step(action)
        if record:
            taus.append(tau)
            actions.append(action)
            controls.append(info["torque"].copy())  # the applied (clipped) torque
            errors.append(info["position_error"])
        if terminated or truncated:
            break
    wall = time.perf_counter() - t0
    out: dict[str, Any] = {"wall": wall, "sim_time": info["time"], "terminated": bool(terminated)}
    if record:
        out.update(states=states, taus=taus, actions=actions, errors=errors)
        out["segment"] = _Segment(start, controls, env.unwrapped.data.qpos.copy())
    return out


def _per_call_us(fn: Any, items: list[Any], repeats: int) -> float:
    """Median over repeats of the mean microseconds of fn(*item) over all items."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for item in items:
            fn(*item)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)) / len(items) * 1e6


def _breakdown(env: gym.Env, name: str, rec: dict[str, Any], seed: int, repeats: int) -> dict[str, float]:
    ctrl = make_controller(name)
    trajectory = env.unwrapped.trajectory
    limits = env.unwrapped.torque_limits

    def controller_pass(*_: Any) -> None:
        ctrl.reset(trajectory)
        for t, q, dq in rec["states"]:
            ctrl(t, q, dq)

    def env_pass(*_: Any) -> None:
        env.reset(seed=seed)
        step = env.step
        for a in rec["actions"]:
            step(a)

    n = len(rec["actions"])
    physics_block, exact = _replay_block(
        env.unwrapped.model, env.unwrapped.frame_skip, [rec["segment"]], cold_start=True
    )
    physics = float(np.median([physics_block() for _ in range(repeats)]))
    return {
        "controller_us_per_step": _per_call_us(controller_pass, [()], repeats) / n,
        "torques_to_action_us_per_step": _per_call_us(
            torques_to_action, [(tau, limits) for tau in rec["taus"]], repeats
        ),
        "env_step_us_per_step": _per_call_us(env_pass, [()], repeats) / n,
        "mj_step_us_per_step": physics / n * 1e6,
        "replay_exact": bool(exact[0]),
    }


def trajectory_samples(cfg: BenchConfig) -> dict[str, float]:
    """Per preset: microseconds per scalar ``sample(t)``, the median of ``repeats`` interleaved
    blocks of ``env_steps`` calls at times spread over the trajectory."""

    def block(trajectory: Any) -> Any:
        times = np.linspace(0.0, float(trajectory.duration), cfg.env_steps).tolist()

        def run() -> float:
            start = time.perf_counter()
            for t in times:
                trajectory.sample(t)
            return time.perf_counter() - start

        return run

    blocks = {name: block(preset(name)) for name in PRESET_NAMES + JOINT_PRESET_NAMES}
    seconds = interleaved(blocks, cfg.repeats)
    return {name: 1e6 / median_rate(cfg.env_steps, s) for name, s in seconds.items()}


def closed_loop(cfg: BenchConfig) -> dict[str, Any]:
    """Per controller: the real-time factor (median over episodes) and the per-step breakdown; the
    trajectories' scalar sample time."""
    results: dict[str, Any] = {"trajectory_sample_us": trajectory_samples(cfg)}
    kwargs = SCENARIOS[SCENARIO].make_kwargs()
    for name in CONTROLLERS:
        env = gym.make(puma_env.ENV_ID, **kwargs)
        ctrl = make_controller(name)
        warm = _episode(env, ctrl, cfg.seed, record=True)  # warm-up, and the inputs of the breakdown
        episodes = [_episode(env, ctrl, cfg.seed + k, record=False) for k in range(cfg.closed_loop_episodes)]
        factors = [e["sim_time"] / e["wall"] for e in episodes]
        steps = len(warm["actions"])
        errors = np.asarray(warm["errors"])
        results[name] = {
            "real_time_factor": float(np.median(factors)),
            "episode_wall_s": float(np.median([e["wall"] for e in episodes])),
            "sim_time_s": float(episodes[0]["sim_time"]),
            "steps": steps,
            "completed": not any(e["terminated"] for e in episodes),
            "rms_position_error_mm": 1e3 * math.sqrt(float(np.mean(errors**2))),
            **_breakdown(env, name, warm, cfg.seed, max(1, cfg.repeats // 3)),
        }
        env.close()
    return results


if __name__ == "__main__":  # its sections alone, as python -m benchmarks --only closed_loop
    from benchmarks.__main__ import run_sections_alone

    raise SystemExit(run_sections_alone(("closed_loop",)))
