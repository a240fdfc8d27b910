"""``python -m benchmarks.python_cost``: the env's own Python per step, with its physics taken out.

The env's Python (action checks, torques, observation, reward terms, flags, ``info``, autoresets)
is timed alone by ``benchmarks.timing.PlantReplay``: one run of a block records the states the
physics reached, and from then on every step hands them back with no MuJoCo call. Three figures,
medians over interleaved rounds:

* the vector env (``gym.make_vec``, N = 64), per batch step of 64 envs;
* the single env (``gym.make``), per step;
* the same 64 envs through SB3's ``VecEnv`` face (``puma_env.sb3.PumaTrackSB3VecEnv``: a list of
  64 ``info`` dicts per step, ended envs reset in the same step), per batch step.

All with pre-drawn uniform random actions (autoresets included), as in ``python -m benchmarks``.

For comparing code changes. On a shared machine the times drift (by 1.5 x within a day on the
2-core machine of ``benchmarks/RESULTS.md``), more than most changes move them; so compare two
revisions in alternating processes, each one timing that revision's code::

    python -m benchmarks.python_cost --revisions 516f778 HEAD --rounds 6

This checks both out into temporary git worktrees and runs this file against each in turn; it
prints every process's figures and, per pair of neighbouring processes, the second revision's time
over the first's. The revisions must have ``PlantReplay`` (since commit 195dae4).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from puma_env.validation import whole_rule
from train.help_format import HelpFormatter


@dataclass(frozen=True)
class CostConfig:
    """Block sizes: batch steps of the vector env and the SB3 face, steps of the single env,
    interleaved rounds."""

    vector_steps: int = 300
    single_steps: int = 2000
    repeats: int = 7

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{field.name} must be a whole number >= 1, got {value!r}")

    def as_args(self) -> list[str]:
        """The command-line options that give this config."""
        return [f"--{field.name.replace('_', '-')}={getattr(self, field.name)}" for field in fields(self)]


def measure(cfg: CostConfig) -> dict[str, float]:
    """The three figures for the code on ``sys.path`` [us per step], with ``python -m benchmarks``'s
    batch size and seed."""
    import gymnasium as gym

    import puma_env
    from benchmarks.config import BenchConfig
    from benchmarks.physics import _env_block
    from benchmarks.timing import PlantReplay, interleaved, random_actions
    from benchmarks.vector import _vector_block, make_vec
    from puma_env.sb3 import PumaTrackSB3VecEnv

    bench = BenchConfig()
    venv = make_vec(bench.batch_num_envs)
    single = gym.make(puma_env.ENV_ID)
    space = venv.action_space
    vector_actions = random_actions(space.low, space.high, cfg.vector_steps, bench.seed)
    vector = PlantReplay(venv.unwrapped.core.plants, _vector_block(venv, vector_actions, bench.seed))
    actions = random_actions(single.action_space.low, single.action_space.high, cfg.single_steps, bench.seed)
    single_env = PlantReplay(single.unwrapped.core.plants, _env_block(single, actions, bench.seed))
    sb3_venv = PumaTrackSB3VecEnv(make_vec(bench.batch_num_envs))
    sb3 = PlantReplay(sb3_venv.core.plants, _sb3_block(sb3_venv, vector_actions, bench.seed))
    blocks = {"vector": vector, "single": single_env, "sb3": sb3}
    for block in blocks.values():  # warm-up
        block()
    seconds = interleaved(blocks, cfg.repeats)
    if not all(block.exact for block in blocks.values()):
        raise RuntimeError("a replayed block did not end on the recorded states")
    for env in (venv, single, sb3_venv):
        env.close()
    return {
        "vector_python_only_us_per_step": statistics.median(seconds["vector"]) * 1e6 / cfg.vector_steps,
        "single_python_only_us_per_step": statistics.median(seconds["single"]) * 1e6 / cfg.single_steps,
        "sb3_python_only_us_per_step": statistics.median(seconds["sb3"]) * 1e6 / cfg.vector_steps,
    }


def _sb3_block(venv: Any, actions: Any, seed: int) -> Callable[[], float]:
    """``venv`` (SB3's ``VecEnv`` API: same-step resets) stepped through ``actions`` from seed ``seed``."""

    def block() -> float:
        venv.seed(seed)
        venv.reset()
        step = venv.step
        t0 = time.perf_counter()
        for a in actions:
            step(a)
        return time.perf_counter() - t0

    return block


def compare(revisions: list[str], rounds: int, cfg: CostConfig) -> list[dict[str, Any]]:
    """Run ``measure`` against each revision's code in alternating processes, ``rounds`` times."""
    if rounds < 1:
        raise ValueError(f"--rounds must be {whole_rule(1)}, got {rounds}")
    from benchmarks.revisions import worktrees  # not at the top: this file also runs on revisions without it

    runs: list[dict[str, Any]] = []
    with worktrees(revisions, "python-cost-") as (tmp, trees):
        for r in range(rounds):
            for rev, tree in zip(revisions, trees, strict=True):
                env = {**os.environ, "PYTHONPATH": str(tree)}
                out = subprocess.run(
                    [sys.executable, str(Path(__file__).resolve()), "--json", *cfg.as_args()],
                    cwd=tmp, env=env, check=True, capture_output=True, text=True,
                )  # fmt: skip
                run = {"round": r, "revision": rev, **json.loads(out.stdout)}
                runs.append(run)
                print(json.dumps(run), flush=True)
    return runs


def report(runs: list[dict[str, Any]], revisions: list[str]) -> None:
    """Medians per revision and the paired ratios (each later revision over the first, same round)."""
    figures = [key for key in runs[0] if key.endswith("_us_per_step")]
    for key in figures:
        print(f"\n{key}")
        by_rev = {rev: [run[key] for run in runs if run["revision"] == rev] for rev in revisions}
        for rev, values in by_rev.items():
            print(f"  {rev:>12}: median {statistics.median(values):7.1f} us  ({', '.join(f'{v:.0f}' for v in values)})")
        for rev in revisions[1:]:
            ratios = [b / a for a, b in zip(by_rev[revisions[0]], by_rev[rev], strict=True)]
            spread = f"{min(ratios):.3f}-{max(ratios):.3f}"
            print(f"  {rev} / {revisions[0]}: median {statistics.median(ratios):.3f} ({spread})")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter,
        prog="python -m benchmarks.python_cost",
        description="The env's own Python per step, with its physics taken out: the vector env (N = 64), the single "
        "env, the SB3 face (N = 64).",
    )
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON line")
    parser.add_argument(
        "--revisions", nargs="+", metavar="REV", help="git revisions to compare in alternating processes"
    )
    parser.add_argument("--rounds", type=int, help="processes per revision (with --revisions; default 6)")
    defaults = CostConfig()
    parser.add_argument("--vector-steps", type=int, default=defaults.vector_steps, help="batch steps per block")
    parser.add_argument("--single-steps", type=int, default=defaults.single_steps, help="single env steps per block")
    parser.add_argument("--repeats", type=int, default=defaults.repeats, help="interleaved rounds in a process")
    args = parser.parse_args(argv)
    try:
        cfg = CostConfig(args.vector_steps, args.single_steps, args.repeats)
    except ValueError as error:
        parser.error(str(error))
    if args.rounds is not None and not args.revisions:
        parser.error("--rounds counts the processes per revision: it needs --revisions")
    if args.revisions:
        args.rounds = 6 if args.rounds is None else args.rounds
        from benchmarks.revisions import comparison_problem

        if (problem := comparison_problem(args.revisions, args.rounds)) is not None:
            parser.error(problem)
        report(compare(args.revisions, args.rounds, cfg), args.revisions)
        return
    figures = measure(cfg)
    print(json.dumps(figures) if args.json else "\n".join(f"{k}: {v:.1f}" for k, v in figures.items()))


if __name__ == "__main__":
    main()
