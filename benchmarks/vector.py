"""The batched core: the vector env against its physics ceiling and against the single env, the
single env against Reacher-v5, the OSC closed loop over a batch of seeds, and EnvPool beside them.

All blocks of a section run in interleaved rounds (``benchmarks.timing``); a ratio is the median of
the per-round ratios of the two rates.

* ceiling: ``mujoco.rollout`` alone on the vector env's own N plants with its thread count (one
  persistent ``Rollout``, threads = cores), ``frame_skip`` steps of a zero-order hold per call,
  replaying the vector block below: each call starts from the states the env stepped from, with the
  torques it applied (the same physics, without the env around it). The same replay on one thread
  (``Rollout(nthread=0)``: the calling thread steps every plant) gives the threads' speed-up, and
  the ceiling in simulated time over wall time (``ceiling_real_time_factor``) is what no closed
  loop on this machine can exceed. The same replay with MuJoCo's default chunks (about ten per
  thread, where the env cuts one per thread) says what the env's chunking gains
  (``ceiling_over_default_chunks``).
* vector: ``gym.make_vec("PumaTrack-v0", num_envs=N, vectorization_mode="vector_entry_point")``
  with pre-drawn uniform random actions (episodes end on the position-error bound after about 30
  steps: autoresets included).
* the env's parts: the vector block's own ``mujoco.rollout`` calls are clocked
  (``benchmarks.timing.RolloutClock``); the rest of its time is the env's Python, which is timed
  again on a second vector env whose physics is taken out (``benchmarks.timing.PlantReplay``: each
  step hands back the recorded states, so the same Python runs with no MuJoCo in between).
  ``vector_over_ceiling_python_only`` is the share the env would leave the physics if its Python
  cost between the physics calls what it costs alone. A third vector env replays the same way but
  sleeps, in each step, as long as the ceiling's step takes (``PlantReplay(pause=...)``): its
  Python after a wait with no physics in it (``vector_python_after_pause_us_per_step``), to tell
  a cost of the physics threads from a cost of waiting.
* single: ``gym.make("PumaTrack-v0")`` and ``gym.make("Reacher-v5")``, the same kind of actions,
  resets included.
* OSC closed loop: N seeds of C4 in the vector env, the batched ``OperationalSpaceController``
  through ``torques_to_action``, until every episode has ended (one batch of episodes per round, a
  new seed each); simulated time summed over the envs over the wall time of reset plus steps, and
  per round that real-time factor over the ceiling's (``over_ceiling``: the share of the physics'
  own rate that the controller and the env leave; the ceiling of the loop's own N, a block of its
  own in the same rounds). The same loop on a second vector env with its
  physics taken out (``PlantReplay``, one fixed seed) times the OSC and the env alone
  (``python_only_real_time_factor``); ``real_time_factor_python_as_alone`` combines that with the
  ceiling, 1 / (1 / python + 1 / physics): the loop's rate were its Python as fast between the
  physics calls as it is alone.
* EnvPool (when installed): ``envpool.make_gymnasium("Reacher-v5", num_envs=N)`` with random
  actions, against its ceiling measured with our ceiling's yardstick: ``mujoco.rollout`` alone on
  N Reacher-v5 plants with one persistent ``Rollout(nthread=cores)``, one chunk per thread,
  ``frame_skip`` steps per call, replaying a recorded block of random controls (timed in the same
  rounds). The older yardstick, cores x Reacher's single-thread ``mj_step`` rate / frame_skip,
  assumes the threads scale perfectly; it is kept beside it (``envpool_over_cores_mj_step``) to
  show by how much that inflates the ceiling.
"""

from __future__ import annotations

import importlib.util
import statistics
import time
from typing import Any

import gymnasium as gym
import mujoco
import mujoco.rollout
import numpy as np

import puma_env
from benchmarks.config import BenchConfig
from benchmarks.physics import REACHER_ID, _env_block
from benchmarks.timing import PlantReplay, RolloutClock, interleaved, median_ratio, random_actions
from controllers import OperationalSpaceController, torques_to_action
from puma_env.batch import machine_cores, one_chunk_per_thread


def make_vec(num_envs: int, **kwargs: Any) -> Any:
    return gym.make_vec(puma_env.ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)


def _ceiling_block(venv: Any, actions: np.ndarray, seed: int, nthread: int | None = None, default_chunks: bool = False):
    """``mujoco.rollout`` alone on the vector env's plants, thread count (or ``nthread``) and chunks
    (or MuJoCo's default ones), replaying one block of the env (``_vector_block``): from each step's
    recorded states with its recorded torques."""
    plants = venv.unwrapped.core.plants
    venv.reset(seed=seed)
    states, controls = [], []
    for a in actions:
        states.append(plants.state.copy())
        venv.step(a)
        controls.append(np.repeat(plants.control[:, None, :], plants.frame_skip, axis=1))
    threads = plants.nthread if nthread is None else nthread
    chunk_size = None if default_chunks else one_chunk_per_thread(plants.num_envs, threads)
    pool = mujoco.rollout.Rollout(nthread=threads)
    return _rollout_replay(pool, plants.models, threads, list(zip(states, controls, strict=True)), chunk_size), pool


def _rollout_replay(pool: Any, models: list, threads: int, steps: list, chunk_size: int | None):
    """A timed block: one ``pool.rollout`` call per recorded (start states, controls) pair of
    ``steps``, ``frame_skip`` (the controls' second axis) physics steps each."""
    num_envs, skip = steps[0][1].shape[:2]
    out = np.empty((num_envs, skip, steps[0][0].shape[1]))
    sensor = np.empty((num_envs, skip, models[0].nsensordata))
    datas = [mujoco.MjData(models[0]) for _ in range(max(threads, 1))]

    def block() -> float:
        t0 = time.perf_counter()
        for state, control in steps:
            pool.rollout(
                models,
                datas,
                state,
                control,
                skip_checks=True,
                nstep=skip,
                state=out,
                sensordata=sensor,
                chunk_size=chunk_size,
            )
        return time.perf_counter() - t0

    return block


def _vector_block(venv: Any, actions: np.ndarray, seed: int):
    def block() -> float:
        venv.reset(seed=seed)
        step = venv.step
        t0 = time.perf_counter()
        for a in actions:
            step(a)  # next-step autoreset inside
        return time.perf_counter() - t0

    return block


class _ClockedVectorBlock:
    """``_vector_block`` that also keeps, per call, the seconds of the env's own rollout calls."""

    def __init__(self, venv: Any, actions: np.ndarray, seed: int) -> None:
        self._clock = RolloutClock(venv.unwrapped.core.plants)
        self._block = _vector_block(venv, actions, seed)
        self.physics_seconds: list[float] = []

    def __call__(self) -> float:
        before = self._clock.seconds
        seconds = self._block()
        self.physics_seconds.append(self._clock.seconds - before)
        return seconds


def _reacher_mj_step_block(cfg: BenchConfig):
    """``ceiling_steps`` single ``mj_step`` calls of Reacher-v5's model (the older EnvPool ceiling:
    cores x this rate)."""
    reacher = gym.make(REACHER_ID).unwrapped
    reacher.reset(seed=cfg.seed)
    model, data = reacher.model, reacher.data

    def block() -> float:
        t0 = time.perf_counter()
        for _ in range(cfg.ceiling_steps):
            mujoco.mj_step(model, data)
        return time.perf_counter() - t0

    return block, reacher.frame_skip


def _reacher_rollout_block(cfg: BenchConfig, n: int):
    """EnvPool's ceiling on our ceiling's yardstick (``_ceiling_block``): ``mujoco.rollout`` alone
    on ``n`` Reacher-v5 plants, ``Rollout(nthread=cores)``, one chunk per thread, ``frame_skip``
    steps of a zero-order hold per call, replaying ``vector_steps`` recorded calls (each from the
    states the recorded chain stepped from, with uniform random controls in the action box)."""
    reacher = gym.make(REACHER_ID).unwrapped
    reacher.reset(seed=cfg.seed)
    model, skip = reacher.model, reacher.frame_skip
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    threads = machine_cores()
    pool = mujoco.rollout.Rollout(nthread=threads)
    models, datas = [model] * n, [mujoco.MjData(model) for _ in range(threads)]
    state = np.empty((n, mujoco.mj_stateSize(model, spec)))
    mujoco.mj_getState(model, reacher.data, state[0], spec)
    state[:] = state[0]
    low, high = model.actuator_ctrlrange.T
    actions = random_actions(low, high, cfg.vector_steps * n, cfg.seed).reshape(cfg.vector_steps, n, 1, -1)
    controls = [np.repeat(a.astype(np.float64), skip, axis=1) for a in actions]
    out = np.empty((n, skip, state.shape[1]))
    states = []
    for control in controls:  # the recorded chain: each call's start states
        states.append(state.copy())
        pool.rollout(models, datas, state, control, skip_checks=True, nstep=skip, state=out)
        state[:] = out[:, -1]
    steps = list(zip(states, controls, strict=True))
    return _rollout_replay(pool, models, threads, steps, one_chunk_per_thread(n, threads)), pool


def _envpool_block(cfg: BenchConfig, n: int):
    import envpool

    pool = envpool.make_gymnasium(REACHER_ID, num_envs=n, seed=cfg.seed)
    space = pool.action_space  # one env's
    actions = random_actions(space.low, space.high, cfg.vector_steps * n, cfg.seed).reshape(cfg.vector_steps, n, -1)

    def block() -> float:
        pool.reset()
        t0 = time.perf_counter()
        for a in actions:
            pool.step(a)
        return time.perf_counter() - t0

    return block


class _ClosedLoop:
    """OSC over n seeds of C4 in one vector env; each call runs one batch of episodes (reset until
    every env has ended, a new seed per call unless ``new_seed_per_call`` is False) and returns its
    wall time, keeping its real-time factor (simulated time summed over the envs / wall time) and
    whether every episode completed."""

    def __init__(self, cfg: BenchConfig, n: int, new_seed_per_call: bool = True) -> None:
        self.venv = make_vec(n, trajectory="blended_circles")
        self.ctrl = OperationalSpaceController()
        self.n, self.seed, self.new_seed_per_call = n, cfg.seed, new_seed_per_call
        self.factors: list[float] = []
        self.completed = True

    def __call__(self) -> float:
        venv, ctrl, n = self.venv, self.ctrl, self.n
        limits = venv.unwrapped.torque_limits
        t0 = time.perf_counter()
        _, info = venv.reset(seed=self.seed + (len(self.factors) * n if self.new_seed_per_call else 0))
        ctrl.reset(venv.unwrapped.trajectories)
        ended = np.zeros(n, dtype=bool)
        sim_time = np.zeros(n)
        while not ended.all():
            action = torques_to_action(ctrl(info["time"], info["q"], info["dq"]), limits)
            _, _, terminated, truncated, info = venv.step(action)
            done = (terminated | truncated) & ~ended
            sim_time[done] = info["time"][done]
            self.completed = self.completed and not terminated[done].any()
            ended |= done
        wall = time.perf_counter() - t0
        self.factors.append(float(sim_time.sum()) / wall)
        return wall


def _closed_loop(cfg: BenchConfig, n: int) -> dict[str, Any]:
    """The closed loop alone: a warm-up batch, then ``closed_loop_episodes`` batches (the median
    real-time factor)."""
    loop = _ClosedLoop(cfg, n)
    for _ in range(cfg.closed_loop_episodes + 1):
        loop()
    loop.venv.close()
    return {"real_time_factor": float(np.median(loop.factors[1:])), "num_envs": n, "completed": loop.completed}


def vector(cfg: BenchConfig) -> dict[str, Any]:
    """The figures of the module doc."""
    n = cfg.batch_num_envs
    venv = make_vec(n)
    space = venv.action_space
    vector_actions = random_actions(space.low, space.high, cfg.vector_steps, cfg.seed)
    ceiling, pool = _ceiling_block(venv, vector_actions, cfg.seed)
    serial, serial_pool = _ceiling_block(venv, vector_actions, cfg.seed, nthread=0)
    default_chunks, default_pool = _ceiling_block(venv, vector_actions, cfg.seed, default_chunks=True)
    single = gym.make(puma_env.ENV_ID)
    reacher = gym.make(REACHER_ID)
    vector_block = _ClockedVectorBlock(venv, vector_actions, cfg.seed)
    venv_no_physics = make_vec(n)
    python_only = PlantReplay(
        venv_no_physics.unwrapped.core.plants, _vector_block(venv_no_physics, vector_actions, cfg.seed)
    )
    ceiling()  # warm-up; then a ceiling step's seconds (the median of three blocks), the paused replay's waits
    pause = statistics.median(ceiling() for _ in range(3)) / cfg.vector_steps
    venv_paused = make_vec(n)
    python_after_pause = PlantReplay(
        venv_paused.unwrapped.core.plants, _vector_block(venv_paused, vector_actions, cfg.seed), pause=pause
    )

    def env_actions(env: gym.Env) -> np.ndarray:
        return random_actions(env.action_space.low, env.action_space.high, cfg.env_steps, cfg.seed)

    blocks = {
        "ceiling": ceiling,
        "ceiling_one_thread": serial,
        "ceiling_default_chunks": default_chunks,
        "vector": vector_block,
        "vector_python_only": python_only,
        "vector_python_after_pause": python_after_pause,
        "single": _env_block(single, env_actions(single), cfg.seed),
        "reacher": _env_block(reacher, env_actions(reacher), cfg.seed),
    }
    counts = {
        "ceiling": cfg.vector_steps * n,
        "ceiling_one_thread": cfg.vector_steps * n,
        "ceiling_default_chunks": cfg.vector_steps * n,
        "vector": cfg.vector_steps * n,
        "vector_python_only": cfg.vector_steps * n,
    }
    counts.update(single=cfg.env_steps, reacher=cfg.env_steps)
    closed_loop = _ClosedLoop(cfg, cfg.closed_loop_num_envs)
    blocks["osc_closed_loop"] = closed_loop
    # The closed loop's ceiling: the same replay on a vector env of the loop's own N.
    loop_venv = make_vec(cfg.closed_loop_num_envs)
    loop_space = loop_venv.action_space
    loop_actions = random_actions(loop_space.low, loop_space.high, cfg.vector_steps, cfg.seed)
    blocks["closed_loop_ceiling"], loop_pool = _ceiling_block(loop_venv, loop_actions, cfg.seed)
    counts["closed_loop_ceiling"] = cfg.vector_steps * cfg.closed_loop_num_envs
    loop_no_physics = _ClosedLoop(cfg, cfg.closed_loop_num_envs, new_seed_per_call=False)
    loop_python_only = PlantReplay(loop_no_physics.venv.unwrapped.core.plants, loop_no_physics)
    blocks["osc_closed_loop_python_only"] = loop_python_only
    has_envpool = importlib.util.find_spec("envpool") is not None
    if has_envpool:
        blocks["envpool"] = _envpool_block(cfg, n)
        counts["envpool"] = cfg.vector_steps * n
        # EnvPool's ceiling on our yardstick: Reacher's N plants through Rollout(nthread=cores).
        blocks["envpool_ceiling"], envpool_pool = _reacher_rollout_block(cfg, n)
        counts["envpool_ceiling"] = cfg.vector_steps * n
        # The older one: every core running Reacher's single-thread mj_step rate, frame_skip steps per env step.
        blocks["envpool_cores_mj_step"], reacher_skip = _reacher_mj_step_block(cfg)
        counts["envpool_cores_mj_step"] = machine_cores() * cfg.ceiling_steps / reacher_skip
    for block in blocks.values():  # warm-up
        block()
    seconds = interleaved(blocks, cfg.vector_repeats)
    for p in (pool, serial_pool, default_pool, loop_pool, *([envpool_pool] if has_envpool else [])):
        p.close()
    loop_venv.close()
    dt = venv.unwrapped.dt
    venv.close()
    venv_no_physics.close()
    venv_paused.close()
    factors = closed_loop.factors[1:]  # the first call was the warm-up
    closed_loop.venv.close()
    python_only_factors = loop_no_physics.factors[2:]  # the recorded run (with physics), the warm-up
    loop_no_physics.venv.close()
    rates = {name: [counts[name] / s for s in seconds[name]] for name in counts}

    def ratio(a: str, b: str) -> float:
        return median_ratio(rates[a], rates[b])

    us = 1e6 / cfg.vector_steps  # per batch step
    physics_in_step = vector_block.physics_seconds[1:]  # the first block was the warm-up
    python_in_step = [v - p for v, p in zip(seconds["vector"], physics_in_step, strict=True)]
    waits = python_after_pause.pauses[1:]  # the first call was the warm-up
    python_after_wait = [s - w for s, w in zip(seconds["vector_python_after_pause"], waits, strict=True)]
    share_python_only = [c / (c + p) for c, p in zip(seconds["ceiling"], seconds["vector_python_only"], strict=True)]
    ceiling_factors = [c * dt for c in rates["closed_loop_ceiling"]]  # the loop's own N
    # The closed loop's rate were its Python (the OSC and the env) as fast as alone: 1 / (1/python + 1/physics).
    python_as_alone = [1.0 / (1.0 / p + 1.0 / c) for p, c in zip(python_only_factors, ceiling_factors, strict=True)]
    out: dict[str, Any] = {
        "num_envs": n,
        "threads": venv.unwrapped.core.plants.nthread,
        **{f"{name}_steps_per_s": float(np.median(r)) for name, r in rates.items()},
        "ceiling_thread_speedup": ratio("ceiling", "ceiling_one_thread"),
        "ceiling_over_default_chunks": ratio("ceiling", "ceiling_default_chunks"),
        "ceiling_real_time_factor": float(np.median(rates["ceiling"])) * dt,
        "vector_over_ceiling": ratio("vector", "ceiling"),
        # The env's parts per batch step: its rollout calls, its Python between them, the Python alone.
        "vector_rollout_us_per_step": float(np.median(physics_in_step)) * us,
        "vector_rollout_over_ceiling_time": median_ratio(physics_in_step, seconds["ceiling"]),
        "vector_python_us_per_step": float(np.median(python_in_step)) * us,
        "vector_python_only_us_per_step": float(np.median(seconds["vector_python_only"])) * us,
        "vector_python_over_python_only": median_ratio(python_in_step, seconds["vector_python_only"]),
        "vector_over_ceiling_python_only": float(np.median(share_python_only)),
        "python_only_exact": python_only.exact,
        # The same Python after a sleep as long as a ceiling step, no physics run: a wait's own cost.
        "pause_us_per_step": pause * 1e6,
        "vector_python_after_pause_us_per_step": float(np.median(python_after_wait)) * us,
        "vector_python_after_pause_over_python_only": median_ratio(python_after_wait, seconds["vector_python_only"]),
        "python_after_pause_exact": python_after_pause.exact,
        "vector_over_single": ratio("vector", "single"),
        "single_over_reacher": ratio("single", "reacher"),
        "osc_closed_loop": {
            "real_time_factor": float(np.median(factors)),
            # The share of the physics' own rate that the controller and the env leave, per round.
            "over_ceiling": median_ratio(factors, ceiling_factors),
            "ceiling_real_time_factor": float(np.median(ceiling_factors)),
            # The OSC and the env with the physics taken out, and the rate were they as fast between physics calls.
            "python_only_real_time_factor": float(np.median(python_only_factors)),
            "real_time_factor_python_as_alone": float(np.median(python_as_alone)),
            "over_ceiling_python_as_alone": median_ratio(python_as_alone, ceiling_factors),
            "python_only_exact": loop_python_only.exact,
            "num_envs": cfg.closed_loop_num_envs,
            "completed": closed_loop.completed,
        },
        "envpool_installed": has_envpool,
    }
    if has_envpool:
        out["envpool_over_ceiling"] = ratio("envpool", "envpool_ceiling")
        out["envpool_ceiling_thread_speedup"] = ratio("envpool_ceiling", "envpool_cores_mj_step") * machine_cores()
        out["envpool_over_cores_mj_step"] = ratio("envpool", "envpool_cores_mj_step")
    return out


if __name__ == "__main__":  # its sections alone, as python -m benchmarks --only vector
    from benchmarks.__main__ import run_sections_alone

    raise SystemExit(run_sections_alone(("vector",)))
