"""``python -m benchmarks.mpc_call [--json PATH] [--horizon H]``: the time of one control call at N = 1,
for the MPC (``configs/controllers/mpc.yaml``, or with its horizon set to H steps) beside the observer
OSC, in the closed loop of a single env. With ``--horizon`` the results go only where ``--json``
says: ``benchmarks/results-mpc.json`` keeps the shipped config's.

Each controller drives C4 (``nominal``, 2000 steps) and C1 (``circle``, 500 steps, its start at the
torque limits) as the controllers package documents; every call ``ctrl(t, q, dq)`` is timed with
``perf_counter``, warm starts and all. Printed and written (``benchmarks/results-mpc.json``): the
median, 99th percentile and largest call [ms] over the steps of both episodes, the solver's
fallbacks, the same percentiles of the calling thread's CPU time (what the call itself costs, whatever
else runs on the cores), and the MPC's targets (median <= 2 ms, p99 <= 5 ms: real time at 100 Hz with room to
spare). The machine's load average is recorded beside them: other work on the cores shows in p99.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from train.help_format import command_parser

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"  # headless; must precede `import mujoco`

import gymnasium as gym
import numpy as np

import puma_env
from benchmarks.mpc_variants import SHIPPED
from benchmarks.report import json_path_problem, load_average, machine
from controllers import MPCController, make_controller, torques_to_action
from puma_env.files import atomic_write_text
from train.evaluation.scenarios import get_scenarios

DEFAULT_JSON = Path(__file__).resolve().parent / "results-mpc.json"
CONTROLLERS = ("mpc", "osc_observer")
SCENARIOS = ("nominal", "circle")
TARGETS_MS = {"median_ms": 2.0, "p99_ms": 5.0}


def controller(name: str, horizon: int | None = None) -> Any:
    """The controller ``name``; the MPC with ``horizon`` steps (None: the shipped config's)."""
    if name != "mpc" or horizon is None:
        return make_controller(name)  # type: ignore[arg-type]
    return MPCController(dataclasses.replace(SHIPPED, horizon=horizon))


def call_times(name: str, scenario_name: str, horizon: int | None = None) -> tuple[list[float], list[float], int]:
    """Wall and CPU (this thread's) seconds of every control call of one episode (seed 0), and the
    solver's fallbacks."""
    (scenario,) = get_scenarios([scenario_name])
    env = gym.make(puma_env.ENV_ID, **scenario.make_kwargs())
    ctrl = controller(name, horizon)
    times: list[float] = []
    cpu: list[float] = []
    try:
        _, info = env.reset(seed=0)
        ctrl.reset(env.unwrapped.trajectory)
        done = False
        while not done:
            start, start_cpu = time.perf_counter(), time.thread_time()
            tau = ctrl(info["time"], info["q"], info["dq"])
            times.append(time.perf_counter() - start)
            cpu.append(time.thread_time() - start_cpu)
            _, _, terminated, truncated, info = env.step(torques_to_action(tau, env.unwrapped.torque_limits))
            done = terminated or truncated
    finally:
        env.close()
    return times, cpu, int(np.sum(getattr(ctrl, "fallback_count", 0)))


def measure(horizon: int | None = None) -> dict[str, Any]:
    started = datetime.now(UTC).isoformat(timespec="seconds")
    results: dict[str, Any] = {"meta": {"started": started, "load_average_start": load_average(), "machine": machine()}}
    for name in CONTROLLERS:
        times, cpu, fallbacks = [], [], 0
        for scenario in SCENARIOS:
            episode, episode_cpu, fell = call_times(name, scenario, horizon)
            times, cpu, fallbacks = times + episode, cpu + episode_cpu, fallbacks + fell
        ms, cpu_ms = 1e3 * np.array(times), 1e3 * np.array(cpu)
        results[name] = {
            "calls": len(times),
            "median_ms": float(np.median(ms)),
            "p99_ms": float(np.percentile(ms, 99)),
            "max_ms": float(ms.max()),
            "cpu_median_ms": float(np.median(cpu_ms)),
            "cpu_p99_ms": float(np.percentile(cpu_ms, 99)),
            "fallbacks": fallbacks,
        }
    results["mpc"]["horizon"] = SHIPPED.horizon if horizon is None else horizon  # type: ignore[union-attr]
    results["meta"]["load_average_end"] = load_average()
    results["targets"] = {
        key: {"target": bound, "met": results["mpc"][key] <= bound} for key, bound in TARGETS_MS.items()
    }
    return results


def main(argv: list[str] | None = None) -> int:
    parser = command_parser("python -m benchmarks.mpc_call", __doc__)
    parser.add_argument(
        "--json",
        type=Path,
        help=f"where to write (default {DEFAULT_JSON}, the shipped config's run the docs quote; with --horizon: "
        "nowhere, the table only)",
    )
    parser.add_argument("--horizon", type=int, help="the MPC's horizon H [steps] (default: the shipped mpc.yaml's)")
    args = parser.parse_args(argv)
    json_out = DEFAULT_JSON if args.json is None and args.horizon is None else args.json
    unwritable = None if json_out is None else json_path_problem(json_out)
    if unwritable:
        parser.error(unwritable)  # before the measurement, not after it
    if args.horizon is not None:
        try:
            controller("mpc", args.horizon)
        except ValueError as error:
            parser.error(f"--horizon {args.horizon}: {error}")
    results = measure(args.horizon)
    print(f"one control call at N = 1 over {', '.join(SCENARIOS)} (seed 0), MPC horizon {results['mpc']['horizon']}:")
    head = ("calls", "median [ms]", "p99 [ms]", "max [ms]", "CPU median [ms]", "CPU p99 [ms]", "fallbacks")
    print(f"{'controller':<14} " + " ".join(f"{h:>{len(h)}}" for h in head))
    keys = ("calls", "median_ms", "p99_ms", "max_ms", "cpu_median_ms", "cpu_p99_ms", "fallbacks")
    for name in CONTROLLERS:
        r = results[name]
        cells = [
            f"{r[k]:>{len(h)}}" if isinstance(r[k], int) else f"{r[k]:>{len(h)}.3f}"
            for k, h in zip(keys, head, strict=True)
        ]
        print(f"{name:<14} " + " ".join(cells))
    for key, target in results["targets"].items():
        print(f"target mpc {key} <= {target['target']} ms: {'met' if target['met'] else 'MISSED'}")
    print(f"load average {results['meta']['load_average_start']} -> {results['meta']['load_average_end']}")
    if json_out is not None:
        atomic_write_text(json_out, json.dumps(results, indent=2) + "\n")
        print(f"wrote {json_out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
