"""What the puma-train tests share: the smoke config, a tiny run on top of it, a YAML writer, an
interrupt at a step count and a run folder's lock held as another run holds it."""

from __future__ import annotations

import fcntl
import os
import signal
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
import yaml

from train.training.config import TrainConfig, load_config

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "sac_smoke.yaml"  # 1 s episodes, [16, 16] networks, a few hundred steps

# A run of the smoke config cut to what a test of "a run happened" needs: 40 env steps, 20 of them
# with a gradient step, an evaluation and a checkpoint every 20 steps. A run's cost is mostly fixed
# (each evaluation redraws learning_curve.png), so a test that needs no evaluation also sets
# NO_EVAL.
TINY = ("total_steps=40", "sac.learning_starts=20", "eval_freq=20", "checkpoint_freq=20")
NO_EVAL = "eval_freq=100000"


def smoke_config(out: Path, *overrides: str) -> TrainConfig:
    return load_config(SMOKE, overrides, out_dir=str(out))


def tiny_config(out: Path, *overrides: str) -> TrainConfig:
    """The smoke config with ``TINY`` and then ``overrides`` on top."""
    return smoke_config(out, *TINY, *overrides)


def set_args(*overrides: str) -> list[str]:
    """``overrides`` as puma-train arguments: ``--set KEY=VALUE`` each."""
    return [arg for override in overrides for arg in ("--set", override)]


def write_yaml(path: Path, data: object) -> Path:
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def interrupt_at(monkeypatch: pytest.MonkeyPatch, steps: int) -> None:
    """Send this process SIGTERM (which a run takes as Ctrl-C) once, when a run reaches ``steps`` env
    steps: a hook on the checkpoint callback, which every run of the CLI has."""
    from train.training.callbacks import AtomicCheckpointCallback

    original = AtomicCheckpointCallback._on_step
    sent: list[int] = []

    def on_step(self: AtomicCheckpointCallback) -> bool:
        if self.num_timesteps == steps and not sent:
            sent.append(steps)
            os.kill(os.getpid(), signal.SIGTERM)
        return original(self)

    monkeypatch.setattr(AtomicCheckpointCallback, "_on_step", on_step)


@contextmanager
def held_lock(folder: Path, pid: int) -> Iterator[None]:
    """Hold ``folder``'s run lock as another puma-train would (its own open file, naming ``pid``)."""
    folder.mkdir(parents=True, exist_ok=True)
    with (folder / ".lock").open("w", encoding="ascii") as stream:
        fcntl.flock(stream.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        stream.write(f"{pid}\n")
        stream.flush()
        yield
