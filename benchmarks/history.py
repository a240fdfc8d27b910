"""The optimization history of ``PumaTrackEnv``'s hot path, measured in one run: the env as first
committed (``git show BASE:puma_env/env.py``) and the current env with its optimizations switched on
one at a time, in interleaved rounds with Gymnasium's ``Reacher-v5``. Per variant: ``env.step`` time
with random actions (resets included, and the wrappers ``gym.make`` adds, as in the main benchmark),
its ratio to Reacher-v5's rate, and the OSC closed-loop real-time factor on the nominal episode.

``python -m benchmarks.history [--base COMMIT] [--steps N] [--repeats R]``; prints a Markdown table.
Every variant computes the same numbers (the optimizations are bit-for-bit neutral); only the time
differs.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

if __name__ == "__main__":
    import os

    os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker

from benchmarks.physics import REACHER_ID, _env_block
from benchmarks.timing import interleaved, random_actions
from puma_env import env as current
from puma_env import kinematics

BASE_COMMIT = "1e67c9a"  # "Foundation: ... PumaTrack-v0 env" (the env before issue 6)
REPO = Path(__file__).resolve().parents[1]


def _load_base(commit: str) -> type:
    source = subprocess.run(
        ["git", "show", f"{commit}:puma_env/env.py"], cwd=REPO, capture_output=True, text=True, check=True
    ).stdout
    path = Path(tempfile.mkdtemp()) / "env_base.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("puma_env._env_base", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module.PumaTrackEnv


def _variant(flags: int, ik_cache: bool, memo: bool) -> type:
    """The current env with only some optimizations: MuJoCo disable flags (the plant's are 0),
    the reset's IK cache and the trajectory memo."""

    class Variant(current.PumaTrackEnv):
        def __init__(self) -> None:
            super().__init__()
            self.model.opt.disableflags = flags

        def _desired(self, t: float) -> tuple[float, ...]:
            if not memo:
                self._desired_memo = (self.trajectory, None)  # no table: sample every step
            return super()._desired(t)

        def _start_configuration(self, x0: np.ndarray) -> np.ndarray:
            if ik_cache:
                return super()._start_configuration(x0)
            return kinematics.inverse(x0, elbow="down", lengths=self._lengths)

    return Variant


def variants(base: type) -> dict[str, type]:
    contact = int(current.mujoco.mjtDisableBit.mjDSBL_CONTACT)
    island = int(current.mujoco.mjtDisableBit.mjDSBL_ISLAND)
    return {
        "before (first commit)": base,
        "+ step/observe on Python floats, cached views, warning-counter view": _variant(0, False, False),
        "+ collision stage off (no geom can collide)": _variant(contact, False, False),
        "+ island discovery off (one kinematic tree)": _variant(contact | island, False, False),
        "+ reset: start IK cached, one RNG draw": _variant(contact | island, True, False),
        "+ desired-trajectory memo (= current)": current.PumaTrackEnv,
    }


def _osc_block(env_cls: type) -> Any:
    from controllers import make_controller, torques_to_action

    env = env_cls()
    ctrl = make_controller("osc")
    limits = env.torque_limits

    def block() -> float:
        t0 = time.perf_counter()
        _, info = env.reset(seed=0)
        ctrl.reset(env.trajectory)
        while True:
            tau = ctrl(info["time"], info["q"], info["dq"])
            _, _, terminated, truncated, info = env.step(torques_to_action(tau, limits))
            if terminated or truncated:
                break
        return (time.perf_counter() - t0) / info["time"]  # wall seconds per simulated second

    return block


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.history", description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", default=BASE_COMMIT, help=f"commit of the 'before' env (default {BASE_COMMIT})")
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        parser.error(f"--steps and --repeats must be >= 1, got {args.steps} and {args.repeats}")
    classes = variants(_load_base(args.base))
    envs = {name: OrderEnforcing(PassiveEnvChecker(cls())) for name, cls in classes.items()}  # as gym.make
    first = next(iter(envs.values()))
    actions = random_actions(first.action_space.low, first.action_space.high, args.steps, 0)
    blocks = {name: _env_block(env, actions, 0) for name, env in envs.items()}
    reacher = gym.make(REACHER_ID)
    reacher_actions = random_actions(reacher.action_space.low, reacher.action_space.high, args.steps, 0)
    blocks[REACHER_ID] = _env_block(reacher, reacher_actions, 0)
    osc = {name: _osc_block(cls) for name, cls in classes.items()}
    for block in (*blocks.values(), *osc.values()):
        block()  # warm-up
    step_s = interleaved(blocks, args.repeats)
    osc_s = interleaved(osc, max(1, args.repeats // 2))
    before = float(np.median(next(iter(step_s.values()))))
    reacher_t = float(np.median(step_s[REACHER_ID]))
    print(f"{args.steps} random-action steps per block (resets included), median of {args.repeats} rounds\n")
    print("| variant | env.step [us] | speed-up vs before | rate vs Reacher-v5 | OSC closed loop [x real time] |")
    print("|---|---:|---:|---:|---:|")
    for name in classes:
        t = float(np.median(step_s[name]))
        rtf = 1.0 / float(np.median(osc_s[name]))
        print(f"| {name} | {t / args.steps * 1e6:.1f} | {before / t:.2f} | {reacher_t / t:.2f} | {rtf:.1f} |")
    print(f"| {REACHER_ID} (reference) | {reacher_t / args.steps * 1e6:.1f} | | 1.00 | |")


if __name__ == "__main__":
    main()
    sys.exit(0)
