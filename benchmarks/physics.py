"""The physics ceiling and the env's step rate against Gymnasium's Reacher-v5.

* ceiling: raw ``mj_step`` of the plant (``puma_env.model.load_model()``), one call per physics step
  and ``nstep=10`` per call, the same on the env's own model (collision stage skipped, see the env)
  and on Reacher-v5's model for scale;
* env step: ``PumaTrack-v0`` and ``Reacher-v5`` through ``gym.make``, the same pre-drawn uniform
  random actions for both, resets included; plus ``PumaTrack-v0`` unwrapped (the cost of
  Gymnasium's ``OrderEnforcing`` and ``PassiveEnvChecker`` wrappers);
* overhead: the share of a step not spent in ``mj_step``. Each env's applied controls are recorded
  once, then the timed replay runs ``mj_step(nstep=frame_skip)`` on the same model from the same
  states with the same controls (the identical physics, checked bit for bit) and is compared with
  the env's block, round by round. The same replay on the plant without the env's disable flags
  (``PumaTrackEnv`` skips pipeline stages that cannot change a number) times what the flags save and
  checks that they change nothing. The same replay through ``mujoco.rollout`` with one env (what the
  single env's core calls each step, its state read back after each call) times the physics as the
  env runs it, call overhead included: a step can be no faster than that.
* the env's Python: a step less that physics call, against the same block on a second env whose
  physics is taken out (``benchmarks.timing.PlantReplay``: each step hands back the recorded
  states, so everything but MuJoCo runs): what the same Python costs between two physics calls
  and alone, and the PumaTrack / Reacher ratio of an env with no physics at all.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import mujoco
import mujoco.rollout
import numpy as np

import puma_env
from benchmarks.config import BenchConfig
from benchmarks.timing import PhysicsState, PlantReplay, interleaved, median_rate, median_ratio, random_actions
from puma_env import kinematics
from puma_env.model import load_model
from puma_env.trajectories import preset

REACHER_ID = "Reacher-v5"


def _hold_state(model: mujoco.MjModel) -> mujoco.MjData:
    """The plant on the C4 start pose, with gravity-compensating torques so that it stays there."""
    data = mujoco.MjData(model)
    data.qpos[:] = kinematics.inverse(preset("blended_circles").sample(0.0)[0], elbow="down")
    mujoco.mj_forward(model, data)
    data.ctrl[:] = data.qfrc_bias
    return data


def _ceiling_blocks(name: str, model: mujoco.MjModel, data: mujoco.MjData, steps: int) -> dict[str, Any]:
    start = PhysicsState(model, data)
    step = mujoco.mj_step

    def single() -> float:
        start.restore(model, data)
        t0 = time.perf_counter()
        for _ in range(steps):
            step(model, data)
        return time.perf_counter() - t0

    def nstep10() -> float:
        start.restore(model, data)
        t0 = time.perf_counter()
        for _ in range(steps // 10):
            step(model, data, nstep=10)
        return time.perf_counter() - t0

    return {f"{name}_single": single, f"{name}_nstep10": nstep10}


def ceiling(cfg: BenchConfig) -> dict[str, float]:
    """Physics steps per second: the plant, the env's model, Reacher-v5's model."""
    plant = load_model()
    env_model = gym.make(puma_env.ENV_ID).unwrapped.model
    reacher = gym.make(REACHER_ID).unwrapped
    reacher.reset(seed=cfg.seed)
    blocks = {
        **_ceiling_blocks("plant", plant, _hold_state(plant), cfg.ceiling_steps),
        **_ceiling_blocks("env_model", env_model, _hold_state(env_model), cfg.ceiling_steps),
    }
    reacher_blocks = _ceiling_blocks("reacher", reacher.model, reacher.data, cfg.ceiling_steps)
    blocks["reacher_single"] = reacher_blocks["reacher_single"]
    for block in blocks.values():  # warm-up
        block()
    seconds = interleaved(blocks, cfg.repeats)
    steps10 = cfg.ceiling_steps // 10 * 10
    return {
        "plant_mj_step_per_s": median_rate(cfg.ceiling_steps, seconds["plant_single"]),
        "plant_nstep10_physics_steps_per_s": median_rate(steps10, seconds["plant_nstep10"]),
        "env_model_mj_step_per_s": median_rate(cfg.ceiling_steps, seconds["env_model_single"]),
        "env_model_nstep10_physics_steps_per_s": median_rate(steps10, seconds["env_model_nstep10"]),
        "reacher_mj_step_per_s": median_rate(cfg.ceiling_steps, seconds["reacher_single"]),
    }


@dataclass
class _Segment:
    """One episode of a recorded block: its start state, the applied controls, the final qpos."""

    start: PhysicsState
    controls: list[np.ndarray]
    final_qpos: np.ndarray | None = None


def _env_block(env: gym.Env, actions: np.ndarray, seed: int):
    def block() -> float:
        env.reset(seed=seed)  # the same episode sequence every block (and as recorded)
        step, reset = env.step, env.reset
        t0 = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = step(a)
            if terminated or truncated:
                reset()
        return time.perf_counter() - t0

    return block


def _record(env: gym.Env, actions: np.ndarray, seed: int) -> list[_Segment]:
    """The controls the env applies in one block, per episode (what ``_env_block`` replays)."""
    u = env.unwrapped
    env.reset(seed=seed)
    segments = [_Segment(PhysicsState(u.model, u.data), [])]
    for a in actions:
        _, _, terminated, truncated, info = env.step(a)
        segments[-1].controls.append(np.asarray(info.get("torque", u.data.ctrl)).copy())
        if terminated or truncated:
            segments[-1].final_qpos = u.data.qpos.copy()
            env.reset()
            segments.append(_Segment(PhysicsState(u.model, u.data), []))
    segments[-1].final_qpos = u.data.qpos.copy()
    return segments


def _replay_block(model: mujoco.MjModel, frame_skip: int, segments: list[_Segment], cold_start: bool = False):
    """Times only ``ctrl`` writes and ``mj_step(nstep=frame_skip)``; state restores are untimed.
    ``cold_start``: each control step starts the constraint solver from zero acceleration, as
    ``mujoco.rollout`` (the env's physics) does."""
    data = mujoco.MjData(model)
    warmstart = data.qacc_warmstart
    step = mujoco.mj_step
    exact = [True]

    def block() -> float:
        total = 0.0
        ctrl = data.ctrl
        for seg in segments:
            seg.start.restore(model, data)
            t0 = time.perf_counter()
            for u in seg.controls:
                ctrl[:] = u
                if cold_start:
                    warmstart[:] = 0.0
                step(model, data, nstep=frame_skip)
            total += time.perf_counter() - t0
            exact[0] = exact[0] and bool(np.array_equal(data.qpos, seg.final_qpos))
        return total

    return block, exact


def _rollout_replay_block(model: mujoco.MjModel, frame_skip: int, segments: list[_Segment]):
    """``_replay_block`` through ``mujoco.rollout`` on one env (``Rollout(nthread=0)``), one call per
    control step from the state the last call returned, as ``puma_env.batch.PlantBatch`` steps."""
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    data = mujoco.MjData(model)
    pool = mujoco.rollout.Rollout(nthread=0)
    models, datas = [model], [mujoco.MjData(model)]
    state = np.empty((1, mujoco.mj_stateSize(model, spec)))
    control = np.empty((1, frame_skip, model.nu))
    out = np.empty((1, frame_skip, state.shape[1]))
    sensor = np.empty((1, frame_skip, model.nsensordata))
    exact = [True]

    def block() -> float:
        total = 0.0
        for seg in segments:
            seg.start.restore(model, data)
            mujoco.mj_getState(model, data, state[0], spec)
            t0 = time.perf_counter()
            for u in seg.controls:
                control[:] = u
                pool.rollout(
                    models, datas, state, control, skip_checks=True, nstep=frame_skip, state=out, sensordata=sensor
                )
                state[:] = out[:, -1]
            total += time.perf_counter() - t0
            exact[0] = exact[0] and bool(np.array_equal(state[0, 1 : 1 + model.nq], seg.final_qpos))
        return total

    return block, exact


def env_step(cfg: BenchConfig) -> dict[str, Any]:
    """PumaTrack-v0 against Reacher-v5 (steps per second, ratio) and the env's overhead share."""
    puma = gym.make(puma_env.ENV_ID)
    puma_raw = gym.make(puma_env.ENV_ID).unwrapped
    reacher = gym.make(REACHER_ID)
    n = cfg.env_steps
    puma_actions = random_actions(puma.action_space.low, puma.action_space.high, n, cfg.seed)
    reacher_actions = random_actions(reacher.action_space.low, reacher.action_space.high, n, cfg.seed)
    seed = cfg.seed
    blocks = {
        "puma": _env_block(puma, puma_actions, seed),
        "puma_unwrapped": _env_block(puma_raw, puma_actions, seed),
        "reacher": _env_block(reacher, reacher_actions, seed),
    }
    puma_segments = _record(puma, puma_actions, seed)
    reacher_segments = _record(reacher, reacher_actions, seed)
    blocks["puma_mj_step"], puma_exact = _replay_block(
        puma.unwrapped.model, puma.unwrapped.frame_skip, puma_segments, cold_start=True
    )
    plant = copy.copy(puma.unwrapped.model)
    plant.opt.disableflags = load_model().opt.disableflags
    blocks["puma_mj_step_plant"], plant_exact = _replay_block(
        plant, puma.unwrapped.frame_skip, puma_segments, cold_start=True
    )
    blocks["puma_rollout"], rollout_exact = _rollout_replay_block(
        puma.unwrapped.model, puma.unwrapped.frame_skip, puma_segments
    )
    blocks["reacher_mj_step"], reacher_exact = _replay_block(
        reacher.unwrapped.model, reacher.unwrapped.frame_skip, reacher_segments
    )
    puma_no_physics = gym.make(puma_env.ENV_ID)
    python_only = PlantReplay(puma_no_physics.unwrapped.core.plants, _env_block(puma_no_physics, puma_actions, seed))
    blocks["puma_python_only"] = python_only
    for block in blocks.values():  # warm-up: the envs and the replays that are their ratios' denominators
        block()
    seconds = interleaved(blocks, cfg.repeats)
    puma_overhead = [1.0 - p / e for p, e in zip(seconds["puma_mj_step"], seconds["puma"], strict=True)]
    reacher_overhead = [1.0 - p / e for p, e in zip(seconds["reacher_mj_step"], seconds["reacher"], strict=True)]
    us = 1e6 / n
    python_in_step = [e - r for e, r in zip(seconds["puma"], seconds["puma_rollout"], strict=True)]
    return {
        "pumatrack_steps_per_s": median_rate(n, seconds["puma"]),
        "pumatrack_unwrapped_steps_per_s": median_rate(n, seconds["puma_unwrapped"]),
        "reacher_steps_per_s": median_rate(n, seconds["reacher"]),
        "ratio_pumatrack_over_reacher": median_ratio(seconds["reacher"], seconds["puma"]),
        "pumatrack_us_per_step": float(np.median(seconds["puma"])) * us,
        "pumatrack_mj_step_us_per_step": float(np.median(seconds["puma_mj_step"])) * us,
        "pumatrack_overhead_share": float(np.median(puma_overhead)),
        "pumatrack_mj_step_plant_flags_us_per_step": float(np.median(seconds["puma_mj_step_plant"])) * us,
        "pumatrack_rollout_us_per_step": float(np.median(seconds["puma_rollout"])) * us,
        # The PumaTrack / Reacher ratio of an env that cost nothing beyond its physics call: a bound.
        "ratio_rollout_only_over_reacher": median_ratio(seconds["reacher"], seconds["puma_rollout"]),
        # The env's Python: as it runs between physics calls, and alone (the same block, physics taken out).
        "pumatrack_python_us_per_step": float(np.median(python_in_step)) * us,
        "pumatrack_python_only_us_per_step": float(np.median(seconds["puma_python_only"])) * us,
        "python_over_python_only": median_ratio(python_in_step, seconds["puma_python_only"]),
        # The PumaTrack / Reacher ratio of the env with no physics at all.
        "ratio_python_only_over_reacher": median_ratio(seconds["reacher"], seconds["puma_python_only"]),
        "wrapper_us_per_step": (float(np.median(seconds["puma"])) - float(np.median(seconds["puma_unwrapped"]))) * us,
        "reacher_us_per_step": float(np.median(seconds["reacher"])) * us,
        "reacher_mj_step_us_per_step": float(np.median(seconds["reacher_mj_step"])) * us,
        "reacher_overhead_share": float(np.median(reacher_overhead)),
        "pumatrack_frame_skip": int(puma.unwrapped.frame_skip),
        "reacher_frame_skip": int(reacher.unwrapped.frame_skip),
        "pumatrack_episodes_per_block": len(puma_segments),
        "reacher_episodes_per_block": len(reacher_segments),
        "replay_exact": bool(puma_exact[0] and reacher_exact[0] and rollout_exact[0] and python_only.exact),
        "env_flags_exact": bool(plant_exact[0]),
    }


if __name__ == "__main__":  # its sections alone, as python -m benchmarks --only ceiling env_step
    from benchmarks.__main__ import run_sections_alone

    raise SystemExit(run_sections_alone(("ceiling", "env_step")))
