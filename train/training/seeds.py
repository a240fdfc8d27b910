"""Several seeds of one config: ``puma-train CONFIG --seeds 0 1 2 [--jobs 2]``.

Each seed is one ordinary ``puma-train`` run in its own process (``python -m train CONFIG --set
seed=S --out OUT/seed_S``, with the command's other ``--set`` and ``--resume``), so every seed folder
holds the outputs of a single run. At most ``jobs`` run at once (two on a 2-core machine: each
trains with one torch thread); a seed's stdout and stderr go to ``OUT/seed_S/train.log``. Ctrl-C
(SIGINT) reaches every running seed, which saves a checkpoint (SIGTERM to this process is passed
on to them), and the command that continues them all is printed: the same command with
``--resume``, which starts afresh a seed the interrupt stopped before it began. The exit status
is 0 when every seed finished, else the first failing one's.
Each seed's run takes its own folder's lock (``out_dir.RunLock``); a seed folder that another
``puma-train`` holds, or one that already holds a run, stops the command before any seed starts
(``check_seed_folders``).
"""

from __future__ import annotations

import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from puma_env.validation import whole_rule
from train.training.artifacts import RunPaths, latest_checkpoint
from train.training.out_dir import check_out_dir
from train.training.seeding import seed_rule
from train.training.signals import handling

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
    rule = next((r for r in map(seed_rule, sorted(seeds)) if r is not None), None)  # a negative seed's first
    if rule is not None:  # check_seed's rule, said of the list
        raise ValueError(f"--seeds must each be {rule}, got {list(seeds)}")
    return [SeedRun(s, Path(out_dir) / f"seed_{s}") for s in seeds]


def check_seed_folders(runs: Sequence[SeedRun], resume: bool = False) -> list[SeedRun]:
    """``ValueError`` naming the first seed folder its run would refuse (``out_dir.check_out_dir``:
    in use by another run, holding a run a seed would start afresh in, or a file in its place),
    writing nothing: each run checks its own when it starts, this reports it up front instead of
    in that seed's train.log. With ``resume``, returns the seeds without a checkpoint (seeds an
    interrupt stopped before they started), which start afresh, and refuses a resume where no seed
    has one."""
    fresh = [run for run in runs if latest_checkpoint(RunPaths(run.out_dir)) is None] if resume else []
    if resume and len(fresh) == len(runs):
        folders = ", ".join(repr(str(run.out_dir)) for run in runs)
        raise ValueError(f"--resume: no seed folder holds a checkpoint sac_<N>_steps.zip ({folders})")
    for run in runs:
        check_out_dir(RunPaths(run.out_dir), resume and run not in fresh)
    return fresh


def command(config: str, run: SeedRun, overrides: Sequence[str], resume: bool) -> list[str]:
    cmd = [sys.executable, "-m", "train", config, *(f"--set={o}" for o in overrides)]
    cmd += [f"--set=seed={run.seed}", "--out", str(run.out_dir), "-q"]
    return [*cmd, "--resume"] if resume else cmd


def resume_command(config: str, runs: Sequence[SeedRun], overrides: Sequence[str], jobs: int) -> str:
    """The command that continues every seed: the seeds that had not started get the overrides."""
    cmd = ["puma-train", config, "--seeds", *(str(run.seed) for run in runs), "--out", str(runs[0].out_dir.parent)]
    cmd += [*(f"--set={o}" for o in overrides), "--jobs", str(jobs), "--resume"]
    return shlex.join(cmd)


def _last_line(path: Path) -> str:
    try:
        lines = [line for line in path.read_text(encoding="utf-8", errors="replace").splitlines() if line.strip()]
    except OSError as error:
        return f"cannot read it ({error.strerror or error})"
    return lines[-1].strip() if lines else "(empty)"


class _Terminated(KeyboardInterrupt):
    """SIGTERM to the parent: it reaches the seeds only through the parent."""


def _raise_terminated(signum: int, frame: object) -> None:
    raise _Terminated(f"signal {signum}")


def _note_waiting(signum: int, frame: Any) -> None:
    print("puma-train: waiting for the seeds to save their checkpoints", file=sys.stderr, flush=True)


def run_seeds(
    config: str,
    runs: Sequence[SeedRun],
    overrides: Sequence[str],
    resume: bool,
    jobs: int,
    fresh: Sequence[SeedRun] = (),
) -> int:
    """Run every seed, ``jobs`` at a time; print one line per seed as it starts and ends. With
    ``resume`` the seeds of ``fresh`` (``check_seed_folders``) start afresh. Ctrl-C (SIGINT to the
    process group) or SIGTERM to this process stops every running seed, which saves its checkpoint,
    and prints the command that continues them all."""
    if jobs < 1:
        raise ValueError(f"--jobs must be {whole_rule(1)}, got {jobs}")
    pending = list(runs)
    running: list[tuple[SeedRun, subprocess.Popen[bytes], float]] = []
    status = 0
    with handling({signal.SIGTERM: _raise_terminated}):  # SIGTERM reaches the seeds through this
        try:
            while pending or running:
                while pending and len(running) < jobs:
                    run = pending.pop(0)
                    run.out_dir.mkdir(parents=True, exist_ok=True)
                    if resume and run in fresh:
                        print(f"puma-train: seed {run.seed} has no checkpoint in {run.out_dir}: it starts afresh")
                    with run.log.open("ab") as log:
                        cmd = command(config, run, overrides, resume and run not in fresh)
                        proc = subprocess.Popen(cmd, stdout=log, stderr=log)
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
                    if code != 0:  # why, from its log: its last line (a bad config's error, a traceback's end)
                        print(f"puma-train: seed {run.seed}'s {run.log}: {_last_line(run.log)}", flush=True)
                    if code != 0 and status == 0:
                        status = code
        except KeyboardInterrupt as interrupt:
            if isinstance(interrupt, _Terminated):  # Ctrl-C reaches each seed itself (the same process group)
                for _, proc, _ in running:
                    proc.terminate()  # which a run takes as Ctrl-C
            # Let each one save its checkpoint: a second Ctrl-C (which each seed also gets and takes
            # the same way) only prints a note here, not a traceback that leaves the seeds orphaned.
            with handling({signal.SIGINT: _note_waiting, signal.SIGTERM: _note_waiting}):
                for run, proc, _ in running:
                    code = proc.wait()
                    state = {0: "done", 130: "interrupted"}.get(code, f"exited with status {code}")
                    print(f"puma-train: seed {run.seed} {state} ({run.out_dir})", flush=True)
            print(f"puma-train: continue with: {resume_command(config, runs, overrides, jobs)}", flush=True)
            return 130
    return status
