"""Memory: the peak RSS of a long rollout and the RSS drift over a longer soak, in a fresh Python
process (so that nothing else this run has loaded, e.g. torch, counts).

The child warms the env up, reads its RSS (``/proc/self/statm``), resets the kernel's RSS high-water
mark (``/proc/self/clear_refs``), runs the rollout (uniform random actions, resets at episode ends)
and reads the peak (``VmHWM`` of ``/proc/self/status``: the peak of this process's own memory;
``ru_maxrss`` is also reported, but Linux carries it over from the parent across ``exec``, so it
shows the benchmark parent's peak when that was larger). Then it runs the soak and reads the RSS at
evenly spaced points. Run the child directly with ``python -m benchmarks.memory --rollout-steps N
--soak-steps M``; it prints JSON.

The memory one env of the vector env takes: a child builds ``PumaTrackVectorEnv(num_envs=N)``,
resets it and steps it once, reading its RSS before and after each; two children, at a small N and
a large one, give the bytes per env (the growth's difference over the envs' difference: the fixed
part, the model and the libraries, cancels). ``python -m benchmarks.memory --per-env 1000 4000``
runs both and prints JSON (``--vector-env N`` is one child); ``PumaTrackVectorEnv``'s ``ENV_BYTES``
is this figure, rounded up.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from typing import Any

from benchmarks.config import BenchConfig
from puma_env.validation import whole_rule
from train.help_format import command_parser

_PAGE = os.sysconf("SC_PAGE_SIZE")
_MB = 1024.0 * 1024.0
ACTION_CHUNK = 4096  # pre-drawn actions, reused cyclically


def rss_mb() -> float:
    """Resident set size now [MiB]."""
    with open("/proc/self/statm", encoding="ascii") as f:
        return int(f.read().split()[1]) * _PAGE / _MB


def ru_maxrss_mb() -> float:
    """``getrusage`` peak resident set size [MiB] (Linux reports ru_maxrss in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def peak_rss_mb() -> float:
    """Peak resident set size of this process's memory [MiB] (VmHWM)."""
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("/proc/self/status has no VmHWM line")


def reset_peak_rss() -> bool:
    """Reset the VmHWM high-water mark to the current RSS (Linux >= 4.0); False when not allowed."""
    try:
        with open("/proc/self/clear_refs", "w", encoding="ascii") as f:
            f.write("5")
    except OSError:
        return False
    return True


def _rollout(env: Any, actions: Any, steps: int, marks: set[int] | None = None) -> list[tuple[int, float]]:
    step, reset = env.step, env.reset
    n = len(actions)
    readings = []
    for i in range(steps):
        _, _, terminated, truncated, _ = step(actions[i % n])
        if terminated or truncated:
            reset()
        if marks is not None and i + 1 in marks:
            readings.append((i + 1, rss_mb()))
    return readings


def measure(rollout_steps: int, soak_steps: int, samples: int, warmup_steps: int, seed: int) -> dict[str, Any]:
    """Run in the child: the figures of the module docstring."""
    import gymnasium as gym

    import puma_env
    from benchmarks.timing import random_actions

    env = gym.make(puma_env.ENV_ID)
    env.reset(seed=seed)
    actions = random_actions(env.action_space.low, env.action_space.high, ACTION_CHUNK, seed)
    _rollout(env, actions, warmup_steps)
    baseline_rss = rss_mb()
    peak_reset = reset_peak_rss()
    baseline_peak = peak_rss_mb()
    _rollout(env, actions, rollout_steps)
    peak = peak_rss_mb()
    marks = {round(k * soak_steps / (samples - 1)) for k in range(1, samples)}
    start = rss_mb()
    readings = [(0, start), *_rollout(env, actions, soak_steps, marks)]
    end = readings[-1][1]
    values = [r for _, r in readings]
    return {
        "rollout_steps": rollout_steps,
        "rss_after_warmup_mb": baseline_rss,
        "peak_rss_before_rollout_mb": baseline_peak,
        "peak_rss_mb": peak,
        "peak_rss_growth_in_rollout_mb": peak - baseline_peak,
        "peak_reset_before_rollout": peak_reset,
        "ru_maxrss_mb": ru_maxrss_mb(),
        "soak_steps": soak_steps,
        "soak_rss_start_mb": start,
        "soak_rss_end_mb": end,
        "soak_rss_change_mb": end - start,
        "soak_rss_range_mb": max(values) - min(values),
        "soak_rss_readings_mb": [[k, r] for k, r in readings],
    }


VECTOR_STAGES = ("built", "reset", "stepped")  # the vector env's RSS readings after each


def vector_env_rss(num_envs: int, seed: int) -> dict[str, Any]:
    """Run in the child: its RSS [MiB] with the vector env's modules loaded, then after building
    ``PumaTrackVectorEnv(num_envs)``, its ``reset(seed=seed)`` and one step of zero actions."""
    import numpy as np

    from puma_env.vector import PumaTrackVectorEnv

    readings = {"num_envs": num_envs, "before_mb": rss_mb()}
    env = PumaTrackVectorEnv(num_envs=num_envs)
    readings["built_mb"] = rss_mb()
    env.reset(seed=seed)
    readings["reset_mb"] = rss_mb()
    env.step(np.zeros((num_envs, 3)))
    readings["stepped_mb"] = rss_mb()
    return readings


def _child(args: list[str]) -> dict[str, Any]:
    """The JSON a fresh ``python -m benchmarks.memory ARGS`` prints."""
    out = subprocess.run(
        [sys.executable, "-m", "benchmarks.memory", *args], capture_output=True, text=True, check=False
    )
    if out.returncode != 0:
        raise RuntimeError(f"the memory benchmark's child failed ({out.returncode}):\n{out.stderr}")
    return json.loads(out.stdout)


def per_env_memory(small: int, large: int, seed: int) -> dict[str, Any]:
    """The bytes one env of the vector env takes after each stage (``VECTOR_STAGES``): the RSS
    growth of a child of ``large`` envs less that of one of ``small`` envs, over ``large - small``."""
    children = [_child(["--vector-env", str(n), "--seed", str(seed)]) for n in (small, large)]
    growth = [{stage: c[f"{stage}_mb"] - c["before_mb"] for stage in VECTOR_STAGES} for c in children]
    return {
        "vector_num_envs": [small, large],
        **{f"vector_rss_growth_{stage}_mb": [g[stage] for g in growth] for stage in VECTOR_STAGES},
        **{
            f"vector_bytes_per_env_{stage}": (growth[1][stage] - growth[0][stage]) * _MB / (large - small)
            for stage in VECTOR_STAGES
        },
    }


def memory(cfg: BenchConfig) -> dict[str, Any]:
    """Run ``measure`` in a fresh interpreter, then ``per_env_memory``, and return their figures."""
    figures = _child([
        "--rollout-steps", str(cfg.rollout_steps),
        "--soak-steps", str(cfg.soak_steps),
        "--samples", str(cfg.soak_samples),
        "--warmup-steps", str(cfg.warmup_steps),
        "--seed", str(cfg.seed),
    ])  # fmt: skip
    return {**figures, **per_env_memory(cfg.memory_small_num_envs, cfg.memory_large_num_envs, cfg.seed)}


def main(argv: list[str] | None = None) -> None:
    parser = command_parser("python -m benchmarks.memory", __doc__)
    parser.add_argument("--rollout-steps", type=int, help="env steps of the peak-RSS rollout")
    parser.add_argument("--soak-steps", type=int, help="env steps of the RSS-drift soak")
    parser.add_argument("--samples", type=int, default=11, help="RSS readings over the soak (default 11)")
    parser.add_argument("--warmup-steps", type=int, default=2000, help="untimed steps first (default 2000)")
    parser.add_argument("--seed", type=int, default=0, help="the env's reset seed (default 0)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument(
        "--per-env", type=int, nargs=2, metavar=("SMALL", "LARGE"),
        help="instead: the bytes one env of the vector env takes, from a child of SMALL envs and one of LARGE",
    )  # fmt: skip
    mode.add_argument("--vector-env", type=int, metavar="N", help="instead: the RSS of a vector env of N envs")
    args = parser.parse_args(argv)
    if args.vector_env is not None:
        if args.vector_env < 1:
            parser.error(f"--vector-env must be {whole_rule(1)}, got {args.vector_env}")
        print(json.dumps(vector_env_rss(args.vector_env, args.seed)))
        return
    if args.per_env is not None:
        small, large = args.per_env
        if small < 1 or large <= small:
            parser.error(f"--per-env SMALL LARGE must be whole numbers >= 1, LARGE above SMALL, got {small} {large}")
        print(json.dumps(per_env_memory(small, large, args.seed)))
        return
    for name in ("rollout_steps", "soak_steps"):
        if getattr(args, name) is None:
            parser.error(f"--{name.replace('_', '-')} is required (without --per-env or --vector-env)")
    for name in ("rollout_steps", "soak_steps", "warmup_steps"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be {whole_rule(1)}, got {getattr(args, name)}")
    if args.samples < 2:
        parser.error(f"--samples must be {whole_rule(2)}, got {args.samples}")
    print(json.dumps(measure(args.rollout_steps, args.soak_steps, args.samples, args.warmup_steps, args.seed)))


if __name__ == "__main__":
    main()
