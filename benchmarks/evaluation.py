"""The main job's wall time: ``puma-eval`` as a user runs it, against the physics it does.

Each command runs in a fresh process (imports included, as a user waits for them), from an empty
folder, with stdout and stderr to a file (so no progress bar); the commands run in turn, round
after round. The figure is the median wall time over ``eval_repeats`` rounds [s], and its ratio to
the physics ceiling of the same work: the controllers the run plays, each on the runs it plays
(``puma-eval``'s own selection: a default run's MPC only on C4 and C1, no policy trained for a
tracker) in the batches it plays them in (every scenario, seed and path, each on its plant),
stepped by ``mujoco.rollout`` alone for their episodes' planned lengths, with ended envs left out,
under each env's gravity torque at its start (a falling arm costs more per step). The ceiling
leaves out the figures' own runs (the kp sweep, B2c).

    python -m benchmarks --only eval
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, NoReturn

import numpy as np

from benchmarks.config import BenchConfig

# name -> puma-eval arguments (the three runs a user starts most; the quick mode runs the last one).
COMMANDS: dict[str, tuple[str, ...]] = {
    "default": (),
    "no_figures": ("--no-figures",),
    "osc_nominal": ("--controllers", "osc", "--scenarios", "nominal"),
}
QUICK_COMMANDS = ("osc_nominal",)


def run_seconds(args: Sequence[str], environ: Mapping[str, str] | None = None) -> float:
    """Wall time of ``puma-eval ARGS`` in a fresh process from an empty folder [s]; ``environ``:
    variables to set for it beside this process's (e.g. ``PYTHONPATH``, another checkout's code)."""
    with tempfile.TemporaryDirectory() as folder:
        env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), **(environ or {})}
        cmd = [sys.executable, "-m", "train.evaluation", *args, "--out", os.path.join(folder, "out")]
        with open(os.path.join(folder, "log"), "w") as log:
            start = time.perf_counter()
            proc = subprocess.run(cmd, cwd=folder, env=env, stdout=log, stderr=subprocess.STDOUT, check=False)
            seconds = time.perf_counter() - start
        if proc.returncode != 0:
            with open(os.path.join(folder, "log")) as log:
                raise RuntimeError(f"puma-eval {' '.join(args)} failed ({proc.returncode}): {log.read()[-2000:]}")
    return seconds


def run_batches(args: Sequence[str]) -> list[tuple[list[Any], list[Any]]]:
    """The batches ``puma-eval ARGS`` plays, each as (its controllers' specs, its runs): the
    controllers the run plays, each on the runs it plays (see the module doc), read from ARGS as
    ``puma-eval`` reads them (``train.evaluation.cli.run_plan``): UsageError for arguments it
    refuses or cannot parse."""
    from train.evaluation.cli import build_parser, run_plan
    from train.evaluation.episodes import batch_jobs, scenario_runs
    from train.evaluation.specs import UsageError, discover_policies

    def refuse(message: str) -> NoReturn:  # the parser's error as one line, not puma-eval's usage and exit
        raise UsageError(message)

    shipped, _ = discover_policies()
    parser = build_parser(shipped)
    parser.error = refuse  # type: ignore[method-assign]
    specs, scenarios, seeds, _ = run_plan(parser.parse_args(list(args)), shipped)
    every_run = [run for _, _, run in scenario_runs(scenarios, seeds)]
    return [(group, [every_run[i] for i in indices]) for group, indices in batch_jobs(specs, every_run)]


def add_args_option(parser: argparse.ArgumentParser) -> None:
    """The ``--args`` option of a command that measures a ``puma-eval`` run: its arguments."""
    parser.add_argument(
        "--args", default="--no-figures", help="puma-eval's arguments as one string, after '=' (default: %(default)s)"
    )


def parsed_batches(parser: argparse.ArgumentParser, args: Sequence[str]) -> list[tuple[list[Any], list[Any]]]:
    """``run_batches(args)``; arguments ``puma-eval`` refuses end as the parser's error on ``--args``."""
    from train.evaluation.specs import UsageError

    try:
        return run_batches(args)
    except UsageError as error:
        parser.error(f"--args: {error}")


def ceiling_batches(args: Sequence[str]) -> Iterator[Any]:
    """The vector envs of ``puma-eval ARGS``, one per controller of each batch it plays
    (``run_batches``: a group plays as one batch of its controllers' envs), each just reset."""
    from train.evaluation.episodes import batch_env

    for group, runs in run_batches(args):
        for spec in group:
            venv = batch_env(spec, runs)
            venv.reset(seed=[run.seed for run in runs])
            try:
                yield venv
            finally:
                venv.close()


def ceiling_steps(args: Sequence[str]) -> int:
    """The env steps the ceiling of ``puma-eval ARGS`` steps: its episodes' planned lengths."""
    return sum(int(venv.core.max_steps.sum()) for venv in ceiling_batches(args))


def ceiling_seconds(args: Sequence[str]) -> float:
    """The physics of ``puma-eval ARGS`` alone (see the module doc) [s]."""
    import mujoco

    from puma_env.batch import STATE_SPEC, PlantBatch

    total = 0.0
    for venv in ceiling_batches(args):
        lengths = venv.core.max_steps.copy()
        plants = PlantBatch(venv.core.models, venv.frame_skip)
        plants.state[:] = venv.core.plants.state
        hold = np.zeros((venv.num_envs, 3))
        for i, model in enumerate(venv.core.models):  # the gravity torque at the start, in the limits
            data = mujoco.MjData(model)
            mujoco.mj_setState(model, data, plants.state[i], STATE_SPEC)
            mujoco.mj_forward(model, data)
            hold[i] = data.qfrc_bias.clip(-venv.torque_limits, venv.torque_limits)
        start = time.perf_counter()
        for k in range(int(lengths.max())):
            plants.step(hold, active=None if (lengths > k).all() else lengths > k)
        total += time.perf_counter() - start
        plants.close()
    return total


def evaluation(cfg: BenchConfig) -> dict[str, Any]:
    """Per command: its median wall time, the physics ceiling of its work, and their ratio."""
    quick = cfg.repeats < 5  # the test suite's run: the small command only
    commands = {name: args for name, args in COMMANDS.items() if not quick or name in QUICK_COMMANDS}
    # In rounds (each command once a round), so that a machine whose speed drifts over minutes
    # slows every command alike instead of the ones that happen to run last.
    runs: dict[str, list[float]] = {name: [] for name in commands}
    for _ in range(cfg.eval_repeats):
        for name, args in commands.items():
            runs[name].append(run_seconds(args))
    out: dict[str, Any] = {}
    for name, args in commands.items():
        seconds = runs[name]
        ceiling = ceiling_seconds(args)
        median = statistics.median(seconds)
        out[name] = {"seconds": median, "runs_s": seconds, "ceiling_s": ceiling, "over_ceiling": median / ceiling}
    return out


if __name__ == "__main__":  # its sections alone, as python -m benchmarks --only eval
    from benchmarks.__main__ import run_sections_alone

    raise SystemExit(run_sections_alone(("eval",)))
