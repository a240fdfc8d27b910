"""SB3 ``SAC`` (or TQC, CrossQ, PPO) on ``PumaTrack-v0`` from a ``TrainConfig``: the engine behind
``puma-train``. The model comes from ``train.training.models``; everything else (envs, callbacks,
checkpoints, resume, interrupts, ``max_minutes``) is the same for every algorithm.

``Trainer(config, resume)`` validates and builds everything (envs, model, callbacks) and raises
``ValueError`` for a bad config or output folder before any step is trained; ``Trainer.run()``
trains up to ``config.total_steps`` env steps and writes the files of ``train.training.artifacts``.

The run holds the output folder's lock (``out_dir.RunLock``) from the constructor to ``close``:
a second ``Trainer`` on the same folder, in any process, gets a ``ValueError`` naming it.

Interrupts: Ctrl-C (or SIGTERM) during ``run`` saves a checkpoint named with the step count
(``checkpoints/sac_<N>_steps.zip``, plus the replay buffer if configured) and ``model.zip`` (the
model as it stopped) and returns with ``interrupted=True``; a second one while it saves only
prints a note. ``resume=True`` (with the config of ``config.resumed_config``) loads the latest
checkpoint, its replay buffer if saved, and continues with ``reset_num_timesteps=False`` (under
``normalize``: with the checkpoint's ``VecNormalize`` statistics), so the step count, the
evaluation steps and the TensorBoard run continue where they stopped. Evaluation rows after the
checkpoint (from a run killed without the interrupt save), and a last row it was killed while
writing, are dropped first.

Reproducibility (CPU, checked by ``tests/test_train.py``): torch runs single-threaded
(``torch.set_num_threads(1)``, also the fastest on the 2 shared cores) and ``SAC(seed=...)`` (or
``PPO(seed=...)``) seeds Python, NumPy, torch, the action space and the training envs (env i gets
``seed + i``); the evaluation envs get the starts of one env seeded ``seed + 10000`` (on the task
distribution: ``VALIDATION_SEED``, the same validation paths every evaluation), see
``train.training.validation_env``. Two runs with the same config and seed on the same machine
and library versions give bit-for-bit identical evaluation rows and weights, and ``vec_env``
``native`` (the default: one batch) and ``subproc`` give the same rows as ``dummy`` for the same
``n_envs`` (env i is the same env, step for step, in all three);
``torch.use_deterministic_algorithms`` is not needed for that on the CPU. Not covered: other
torch/SB3/MuJoCo versions or CPUs (float kernels may round differently), ``device: cuda``, and a
different ``n_envs``. A resumed run is reproducible given the same checkpoint (it reseeds with
``seed + steps``, moved past the test and validation paths' seeds where it would reach them:
``training_env_seed``) but differs from the uninterrupted run: checkpoints do not store RNG
states, and the training envs start new episodes. Its weights, step count, learning-rate position
and replay buffer are those of the checkpoint: a periodic one is the model after that step's
update, the one a stop writes the model as it stopped.
"""

from __future__ import annotations

import contextlib
import shutil
import signal
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecMonitor

from puma_env.files import atomic_write_text
from puma_env.options import is_sampled
from train.algorithms import algorithm_class
from train.training.artifacts import (
    Checkpoint,
    RunPaths,
    latest_checkpoint,
    parse_eval_rows,
    plot_learning_curve,
    plotting_available,
    read_eval_rows,
    resumable_checkpoint,
    save_checkpoint,
    save_model,
    write_eval_rows,
)
from train.training.buffer_memory import allocation_failed, check_buffer_memory
from train.training.callbacks import AtomicCheckpointCallback, TrackingEvalCallback, WallTimeLimit, WholeUpdates
from train.training.config import (
    EnvConfig,
    TrainConfig,
    dump_config,
    env_trajectory,
    load_config,
    to_dict,
)
from train.training.env_args import env_kwargs
from train.training.models import model_kwargs, normalized, policy_config, zero_action_mean
from train.training.out_dir import RunLock, check_no_run
from train.training.seeding import VALIDATION_SEED, training_env_seed
from train.training.signals import handling
from train.training.validation_env import ValidationVecEnv

EVAL_SEED_OFFSET = 10_000

# Settings a resumed run must share with the run it continues (the rest may change, e.g. total_steps).
_FIXED_ON_RESUME = ("algorithm", "env", "sac", "ppo", "normalize", "seed", "n_envs")


@dataclass(frozen=True)
class EnvFactory:
    """Picklable env constructor for the vectorized envs (a SubprocVecEnv worker calls it)."""

    env: EnvConfig

    def __call__(self) -> gym.Env:
        import puma_env  # registers PumaTrack-v0 in a fresh worker process

        return Monitor(gym.make(puma_env.ENV_ID, **env_kwargs(self.env)))


def make_vec_env(config: TrainConfig) -> VecEnv:
    """The training envs: ``native`` steps all ``n_envs`` as one batch (``puma_env.sb3``); ``dummy``
    and ``subproc`` are SB3's loop and processes over single envs (the same rows, step for step)."""
    if config.vec_env == "native":
        from puma_env.sb3 import PumaTrackSB3VecEnv
        from puma_env.vector import PumaTrackVectorEnv

        return VecMonitor(PumaTrackSB3VecEnv(PumaTrackVectorEnv(config.n_envs, **env_kwargs(config.env))))
    factories = [EnvFactory(config.env) for _ in range(config.n_envs)]
    if config.vec_env == "subproc":
        return SubprocVecEnv(factories)
    return DummyVecEnv(factories)


@dataclass(frozen=True)
class TrainResult:
    out_dir: Path
    num_timesteps: int  # the model's step count at the end
    steps_trained: int  # env steps taken by this run (after a resume: since the checkpoint)
    seconds: float
    interrupted: bool
    time_limited: bool = False  # ended by max_minutes before total_steps

    @property
    def steps_per_second(self) -> float:
        return self.steps_trained / self.seconds if self.seconds > 0 else 0.0


def _evaluation_env(config: TrainConfig) -> VecEnv:
    """The evaluations' envs: the ``n_eval_episodes`` episodes side by side in one batch
    (``train.training.validation_env``); under ``VecNormalize`` wrapped as the training envs are
    (SB3's evaluation copies the statistics wrapper by wrapper), its statistics frozen, rewards raw."""
    # env_kwargs twice: the batch and the env that draws its starts each get their own residual controller.
    env = VecMonitor(ValidationVecEnv(config.n_eval_episodes, env_kwargs(config.env), env_kwargs(config.env)))
    return normalized(env, config, training=False) if config.normalize.enabled else env


def _differences(old: Any, new: Any, path: str) -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        keys = list(dict.fromkeys([*old, *new]))
        return [d for k in keys for d in _differences(old.get(k), new.get(k), f"{path}.{k}")]
    return [] if old == new else [f"{path} ({old!r} -> {new!r})"]


def _raise_keyboard_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _note_saving(signum: int, frame: Any) -> None:
    print("puma-train: saving the checkpoint and model.zip; the run stops once they are written", file=sys.stderr)


class TrainingDiverged(RuntimeError):
    """The policy's parameters became NaN or infinite while it learned; the message says what was kept."""


class Trainer:
    """A prepared ``puma-train`` run; the constructor raises ``ValueError`` before any training."""

    def __init__(self, config: TrainConfig, resume: bool = False, verbose: int = 1) -> None:
        self.config = config
        self.paths = RunPaths(Path(config.out_dir))
        self.verbose = verbose
        if resume:  # before the lock makes the folder
            resumable_checkpoint(self.paths, config.total_steps)
        root = self.paths.root
        made = [p for p in (root, *root.parents) if not p.exists()]  # deepest first; none for a resume
        self.lock = RunLock(self.paths)  # before anything in the folder is read or written
        try:
            self._prepare(resume)
        except BaseException:  # a first run that fails leaves no folder it made (nor its .lock)
            self.close(remove=made)
            raise

    def _prepare(self, resume: bool) -> None:
        config, verbose = self.config, self.verbose
        self.resumed_from = self._check_out_dir(resume)
        torch.set_num_threads(1)  # 2 cores shared with the env and other jobs; also deterministic
        if not plotting_available() and verbose:
            print("matplotlib is not installed (pip install 'puma-env[plot]'): no learning_curve.png")
        try:
            env = make_vec_env(config)
        except ValueError as error:
            raise ValueError(f"env: {error}") from None
        stats = self.resumed_from.vec_normalize if self.resumed_from is not None else None
        if config.normalize.enabled and self.resumed_from is not None and stats is None:
            env.close()
            raise ValueError(f"--resume: no VecNormalize statistics beside {str(self.resumed_from.model)!r}")
        self.env = normalized(env, config, stats)
        self.eval_env = _evaluation_env(config)
        # On the task distribution every evaluation walks the same validation paths (the first
        # n_eval_episodes of the env seeded with VALIDATION_SEED), never training paths.
        sampled = is_sampled(env_trajectory(config.env.trajectory))
        eval_seed = VALIDATION_SEED if sampled else config.seed + EVAL_SEED_OFFSET
        self.eval_env.seed(eval_seed)
        check_buffer_memory(config, self.env.observation_space, self.env.action_space)
        try:
            self.model = self._make_model()
        except MemoryError as error:  # the check's fallback: a system that allots less than its memory
            raise allocation_failed(config, error) from None
        try:
            atomic_write_text(self.paths.config, dump_config(config))
        except OSError as error:
            raise ValueError(f"cannot write {str(self.paths.config)!r} ({error.strerror or error})") from None
        self.time_limit = WallTimeLimit(config.max_minutes) if config.max_minutes is not None else None
        self.evaluation = TrackingEvalCallback(
            self.eval_env,
            self.paths,
            config.eval_freq,
            config.n_envs,
            config.n_eval_episodes,
            verbose,
            reseed=eval_seed,  # every evaluation plays the same episodes, so their rows compare
        )
        self.whole_updates = WholeUpdates()  # first: a held stop ends the run before a periodic checkpoint
        self.callbacks = CallbackList(
            [
                self.whole_updates,
                *([self.time_limit] if self.time_limit is not None else []),
                AtomicCheckpointCallback(self.paths, config.checkpoint_freq, config.n_envs, config.save_replay_buffer),
                self.evaluation,
            ]
        )

    def _check_out_dir(self, resume: bool) -> Checkpoint | None:
        paths = self.paths
        if not resume:
            check_no_run(paths)
            return None
        checkpoint = resumable_checkpoint(paths)
        if paths.config.is_file():
            saved = to_dict(load_config(paths.config))
            new = to_dict(self.config)
            changed = [d for key in _FIXED_ON_RESUME for d in _differences(saved[key], new[key], key)]
            if changed:
                raise ValueError(
                    f"--resume: the config differs from the run in {str(paths.root)!r} in {'; '.join(changed)}; "
                    f"only settings outside {list(_FIXED_ON_RESUME)} may change"
                )
        # A torn last row is what a run killed while it appended it leaves; any other bad row is named.
        rows, torn = parse_eval_rows(paths.eval_csv, drop_torn_last=True)
        if torn or any(row.timesteps > checkpoint.steps for row in rows):
            write_eval_rows(paths.eval_csv, [row for row in rows if row.timesteps <= checkpoint.steps])
        return checkpoint

    def _make_model(self) -> Any:
        config = self.config
        checkpoint = self.resumed_from
        algorithm = algorithm_class(config.algorithm)
        if checkpoint is None:
            model = algorithm(
                "MlpPolicy",
                self.env,
                tensorboard_log=str(self.paths.tensorboard),
                seed=config.seed,
                device=config.device,
                verbose=0,
                **model_kwargs(config),
            )
            if policy_config(config).zero_initial_mean:
                zero_action_mean(model)
            if (base := training_env_seed(config.seed, config.n_envs)) != config.seed:
                self.env.seed(base)  # seed + i would reach a reserved seed: the envs start past it
            return model
        try:
            model = algorithm.load(
                checkpoint.model, env=self.env, device=config.device, tensorboard_log=str(self.paths.tensorboard)
            )
        except (AttributeError, KeyError, TypeError, RuntimeError) as error:  # e.g. a PPO checkpoint read as SAC
            raise ValueError(
                f"--resume: {str(checkpoint.model)!r} does not load as a {config.algorithm.upper()} model of this "
                f"config ({type(error).__name__}: {error})"
            ) from None
        if checkpoint.replay_buffer is not None:
            model.load_replay_buffer(checkpoint.replay_buffer)
        elif hasattr(model, "replay_buffer"):  # SB3 trains once num_timesteps > learning_starts: at once here
            print(
                "puma-train: the checkpoint has no replay buffer (save_replay_buffer: false): the resumed run learns "
                "at once from the transitions it collects from now, a few at first",
                file=sys.stderr,
            )
        # load() reseeded with the original seed; continue with a fresh, still reproducible stream
        # (seed + steps, moved past the validation and test paths' seeds where it would reach them).
        model.set_random_seed(training_env_seed(config.seed + checkpoint.steps, config.n_envs))
        return model

    def run(self) -> TrainResult:
        """Train up to ``total_steps``; on Ctrl-C save a checkpoint and return ``interrupted=True``."""
        config, model, paths = self.config, self.model, self.paths
        start = int(model.num_timesteps)
        remaining = config.total_steps - start
        interrupted = False
        began = time.perf_counter()
        with handling({signal.SIGTERM: _raise_keyboard_interrupt}):  # SIGTERM stops the run as Ctrl-C does
            try:
                if remaining > 0:
                    model.learn(
                        total_timesteps=remaining,
                        callback=self.callbacks,
                        progress_bar=config.progress_bar,
                        reset_num_timesteps=self.resumed_from is None,
                        tb_log_name=config.algorithm.upper(),
                    )
            except KeyboardInterrupt:
                interrupted = True
            except ValueError as error:  # torch refuses a distribution of NaN: the training diverged
                if all(torch.isfinite(p).all() for p in model.policy.parameters()):
                    raise
                latest = latest_checkpoint(paths)
                kept = f"its last checkpoint is {latest.model}" if latest is not None else "it wrote no checkpoint"
                raise TrainingDiverged(
                    f"the training diverged at step {model.num_timesteps}: the policy's parameters are not finite "
                    f"({' '.join(str(error).split())[:80]}...); no model.zip was written and {kept}; a lower "
                    "learning rate or entropy coefficient may help"
                ) from None
            finally:  # the handlers held during an update the run left (an error, its last update)
                interrupted = self.whole_updates.stops.restore() or interrupted
            seconds = time.perf_counter() - began
            # Ctrl-C and SIGTERM only print a note while the end of the run saves: a second Ctrl-C
            # waits for the checkpoint instead of losing it.
            with handling({signal.SIGINT: _note_saving, signal.SIGTERM: _note_saving}):
                latest = latest_checkpoint(paths)
                if latest is None or latest.steps != model.num_timesteps:
                    save_checkpoint(model, paths, config.save_replay_buffer)
                save_model(model, paths.model)  # after Ctrl-C too: the model as it stopped, loadable at once
                rows = read_eval_rows(paths.eval_csv)
                if rows != self.evaluation.drawn or not paths.learning_curve.exists():  # not drawn at the last one
                    plot_learning_curve(rows, paths.learning_curve)
        limited = self.time_limit is not None and self.time_limit.stopped
        steps = int(model.num_timesteps)
        return TrainResult(paths.root, steps, steps - start, seconds, interrupted, limited)

    def close(self, remove: Sequence[Path] = ()) -> None:
        """Close the envs, remove the folders ``remove`` (the run's folder and the parents made for
        it, deepest first: a parent only when empty) while the lock is held, and release it."""
        for env in (getattr(self, "env", None), getattr(self, "eval_env", None)):
            if env is None:
                continue
            with contextlib.suppress(BrokenPipeError, EOFError, ConnectionError):  # workers gone after Ctrl-C
                env.close()
        if remove:
            shutil.rmtree(remove[0], ignore_errors=True)
            for parent in remove[1:]:
                with contextlib.suppress(OSError):  # not empty: left as it is
                    parent.rmdir()
        self.lock.release()


def train(config: TrainConfig, resume: bool = False, verbose: int = 1) -> TrainResult:
    """Prepare and run a training; ``ValueError`` for a bad config before anything is trained."""
    trainer = Trainer(config, resume=resume, verbose=verbose)
    try:
        return trainer.run()
    finally:
        trainer.close()
