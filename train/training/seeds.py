"""Several seeds of one config: ``puma-train CONFIG --seeds 0 1 2 [--jobs 2]``.

Each seed is one ordinary ``puma-train`` run in its own process (``python -m train CONFIG --set
seed=S --out OUT/seed_S``, with the command's other ``--set`` and ``--resume``), so every seed folder
holds the outputs of a single run. At most ``jobs`` run at once (two on a 2-core machine: each
trains with one torch thread); a seed's stdout and stderr go to ``OUT/seed_S/train.log``. Ctrl-C
(SIGINT) reaches every running seed, which saves a checkpoint; the same command with ``--resume``
continues them all. The exit status is 0 when every seed finished, else the first failing one's.
Each seed's run takes its own folder's lock (``artifacts.RunLock``); a seed folder that another
``puma-train`` holds stops the command before any seed starts (``check_seed_folders``).
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from puma_env.validation import whole_rule
from train.training.artifacts import RunPaths, check_unlocked

POLL_S = 0.1  # s between looks at the running seeds: a finished seed's line (and the next seed) within it


@dataclass(frozen=True)
class SeedRun:
    seed: int
    out_dir: Path

    @property
    def log(self) -> Path:
        return self.out_dir / "train.log"


def seed_runs(out_dir: str | Path, seeds: Sequence[int]) -> list[SeedRun]:
    if not seeds:
        raise ValueError("--seeds needs at least one seed")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds must not repeat a seed, got {list(seeds)}")
    if any(s < 0 for s in seeds):
        raise ValueError(f"--seeds must each be {whole_rule(0)}, got {list(seeds)}")
    return [SeedRun(s, Path(out_dir) / f"seed_{s}") for s in seeds]


def check_seed_folders(runs: Sequence[SeedRun]) -> None:
    """``ValueError`` naming the first seed folder in use by another run (each run locks its own
    when it starts; this only reports a clash up front instead of in that seed's train.log)."""
    for run in runs:
        check_unlocked(RunPaths(run.out_dir))


def command(config: str, run: SeedRun, overrides: Sequence[str], resume: bool) -> list[str]:
    cmd = [sys.executable, "-m", "train", config, *(f"--set={o}" for o in overrides)]
    cmd += [f"--set=seed={run.seed}", "--out", str(run.out_dir), "-q"]
    return [*cmd, "--resume"] if resume else cmd


def run_seeds(config: str, runs: Sequence[SeedRun], overrides: Sequence[str], resume: bool, jobs: int) -> int:
    """Run every seed, ``jobs`` at a time; print one line per seed as it starts and ends."""
    if jobs < 1:
        raise ValueError(f"--jobs must be {whole_rule(1)}, got {jobs}")
    pending = list(runs)
    running: list[tuple[SeedRun, subprocess.Popen[bytes], float]] = []
    status = 0
    try:
        while pending or running:
            while pending and len(running) < jobs:
                run = pending.pop(0)
                run.out_dir.mkdir(parents=True, exist_ok=True)
                with run.log.open("ab") as log:
                    proc = subprocess.Popen(command(config, run, overrides, resume), stdout=log, stderr=log)
                running.append((run, proc, time.perf_counter()))
                print(f"puma-train: seed {run.seed} started (log {run.log})", flush=True)
            time.sleep(POLL_S)
            for entry in list(running):
                run, proc, began = entry
                code = proc.poll()
                if code is None:
                    continue
                running.remove(entry)
                minutes = (time.perf_counter() - began) / 60.0
                state = "done" if code == 0 else f"exited with status {code}"
                print(f"puma-train: seed {run.seed} {state} after {minutes:.1f} min ({run.out_dir})", flush=True)
                if code != 0 and status == 0:
                    status = code
    except KeyboardInterrupt:
        for _, proc, _ in running:  # each child got the SIGINT too (same process group): let it checkpoint
            proc.wait()
        return 130
    return status
