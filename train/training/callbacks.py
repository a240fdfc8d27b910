"""SB3 callbacks of ``puma-train``: evaluation with the tracking error, atomic checkpoints.

Both count their period in env steps from the model's step count, so a resumed run evaluates
and checkpoints at the same steps as an uninterrupted one (SB3's own callbacks count calls since
the current ``learn``).
"""

from __future__ import annotations

import time
import warnings
from collections import defaultdict
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
from stable_baselines3.common.vec_env import VecEnv

from train.training.artifacts import (
    EvalRow,
    RunPaths,
    append_eval_row,
    plot_learning_curve,
    read_eval_rows,
    save_checkpoint,
    save_model,
)
from train.training.signals import HeldStops


def _calls_per_period(steps: int, n_envs: int) -> int:
    return max(steps // n_envs, 1)


class TrackingEvalCallback(EvalCallback):
    """SB3's ``EvalCallback`` (deterministic policy) that also measures the tracking error.

    During each evaluation it collects ``info["position_error"]`` of every step; it logs
    ``eval/tracking_rms_mm`` and ``eval/max_error_mm`` next to SB3's ``eval/mean_reward`` (same
    TensorBoard step), appends an ``EvalRow`` to ``eval.csv``, redraws the learning curve and keeps
    the model of the best mean return in ``best/best_model.zip`` (saved atomically, which SB3's
    own best-model save is not). ``tracking_rms_mm`` is the mean over the evaluation episodes of
    each one's RMS position error over the steps it survived; read it with ``mean_length``.
    """

    def __init__(self, eval_env: VecEnv, paths: RunPaths, eval_freq: int, n_envs: int,
                 n_eval_episodes: int, verbose: int = 1, reseed: int | None = None) -> None:  # fmt: skip
        super().__init__(
            eval_env,
            n_eval_episodes=n_eval_episodes,
            eval_freq=_calls_per_period(eval_freq, n_envs),
            log_path=None,
            best_model_save_path=None,  # saved atomically below
            deterministic=True,
            verbose=0,
        )
        self.paths = paths
        self.reseed = reseed  # reseed the eval env before each evaluation: the same episodes every time
        self.print_summary = verbose >= 1
        self._errors: dict[int, list[float]] = defaultdict(list)
        self._episode_rms: list[float] = []
        self._episode_max: list[float] = []
        self._episode_length: list[int] = []
        self._episode_orientation: list[float] = []
        self._episode_variation: list[float] = []
        self._began = time.perf_counter()
        self.drawn: list[EvalRow] | None = None  # the rows of the last learning curve drawn
        self._rows_before: list[EvalRow] = []  # eval.csv when training (re)started

    def _init_callback(self) -> None:
        with warnings.catch_warnings():
            # A SubprocVecEnv for training and a DummyVecEnv for evaluation is intended.
            warnings.filterwarnings("ignore", message="Training and eval env are not of the same type")
            super()._init_callback()
        self.n_calls = self.model.num_timesteps // self.model.n_envs
        self._began = time.perf_counter()  # the wall time of eval rows counts from here
        # A resumed run keeps the best return evaluated before it.
        self._rows_before = read_eval_rows(self.paths.eval_csv)
        if self._rows_before and self.paths.best_model.is_file():
            self.best_mean_reward = max(row.mean_return for row in self._rows_before)

    def _on_training_start(self) -> None:
        # A resumed run whose checkpoint is at an evaluation step it has no row of was stopped
        # during that evaluation (the checkpoint is saved first): play it now, as an uninterrupted
        # run did there, rather than skip it for good.
        steps = int(self.model.num_timesteps)
        due = self.eval_freq > 0 and steps > 0 and self.n_calls % self.eval_freq == 0
        if due and all(row.timesteps != steps for row in self._rows_before):
            self._on_step()

    def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        super()._log_success_callback(locals_, globals_)
        info = locals_["info"]
        errors = self._errors[locals_["i"]]
        errors.append((float(info["position_error"]), float(info["orientation_error"]), *info["torque"]))
        if locals_["done"]:
            steps = np.asarray(errors)
            e = steps[:, 0]
            self._episode_rms.append(float(np.sqrt(np.mean(e**2))))
            self._episode_max.append(float(e.max()))
            self._episode_length.append(len(e))
            self._episode_orientation.append(float(np.sqrt(np.mean(steps[:, 1] ** 2))))
            self._episode_variation.append(float(np.sum(np.abs(np.diff(steps[:, 2:], axis=0)))))
            errors.clear()
            # Recorded here, inside the evaluation, so SB3's dump at its end writes them with
            # eval/mean_reward; the last episode's call leaves the mean over all of them.
            self.logger.record("eval/tracking_rms_mm", 1e3 * float(np.mean(self._episode_rms)))
            self.logger.record("eval/max_error_mm", 1e3 * float(np.max(self._episode_max)))

    def _on_step(self) -> bool:
        evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if not evaluating:
            return super()._on_step()
        self._errors.clear()
        self._episode_rms, self._episode_max, self._episode_length = [], [], []
        self._episode_orientation, self._episode_variation = [], []
        wall = time.perf_counter() - self._began
        if self.reseed is not None:
            self.eval_env.seed(self.reseed)
        previous_best = self.best_mean_reward
        continue_training = super()._on_step()
        row = EvalRow(
            timesteps=int(self.num_timesteps),
            mean_return=float(self.last_mean_reward),
            mean_length=float(np.mean(self._episode_length)),
            tracking_rms_mm=1e3 * float(np.mean(self._episode_rms)),
            max_error_mm=1e3 * float(np.max(self._episode_max)),
            orientation_rms_mrad=1e3 * float(np.mean(self._episode_orientation)),
            torque_variation_nm=float(np.mean(self._episode_variation)),
            wall_s=wall,
        )
        append_eval_row(self.paths.eval_csv, row)
        self.drawn = read_eval_rows(self.paths.eval_csv)
        plot_learning_curve(self.drawn, self.paths.learning_curve)
        best = self.best_mean_reward > previous_best
        if best:
            save_model(self.model, self.paths.best_model)
        if self.print_summary:
            print("\n".join(eval_lines(row, best)), flush=True)
        return continue_training


def eval_lines(row: EvalRow, best: bool) -> list[str]:
    """What an evaluation prints: two lines within 100 columns, the return first, then the errors."""
    return [
        f"eval at {row.timesteps} steps ({row.wall_s:.0f} s): return {row.mean_return:.1f}, "
        f"length {row.mean_length:.0f}" + (" (new best)" if best else ""),
        f"  tracking RMS {row.tracking_rms_mm:.2f} mm, max {row.max_error_mm:.1f} mm, "
        f"orientation {row.orientation_rms_mrad:.1f} mrad, Σ|Δτ| {row.torque_variation_nm:.0f} Nm",
    ]


class AtomicCheckpointCallback(CheckpointCallback):
    """SB3's ``CheckpointCallback`` with atomic saves, periods in env steps, one replay buffer kept.
    A checkpoint due at a step is written when the next rollout starts: by then SB3 has stored that
    step's transitions and trained on them (SAC's gradient steps, PPO's update of the rollout), so
    the checkpoint of N steps is the model of N steps. The last one is written by the run's end: the
    model as it stopped (after Ctrl-C or ``max_minutes``, without the update of a step or rollout
    SB3 had not trained on yet)."""

    def __init__(self, paths: RunPaths, checkpoint_freq: int, n_envs: int, save_replay_buffer: bool) -> None:
        super().__init__(
            save_freq=_calls_per_period(checkpoint_freq, n_envs),
            save_path=str(paths.checkpoints),
            save_replay_buffer=save_replay_buffer,
        )
        self.paths = paths

    def _init_callback(self) -> None:
        super()._init_callback()
        self.n_calls = self.model.num_timesteps // self.model.n_envs
        self._due = False

    def _on_step(self) -> bool:
        self._due = self._due or self.n_calls % self.save_freq == 0
        return True

    def _on_rollout_start(self) -> None:
        if self._due:
            save_checkpoint(self.model, self.paths, self.save_replay_buffer)
            self._due = False


class WallTimeLimit(BaseCallback):
    """Ends the training (SB3: ``_on_step`` returns False) once ``minutes`` of wall time have passed
    since ``learn`` began; ``stopped`` tells whether it did."""

    def __init__(self, minutes: float) -> None:
        super().__init__()
        self.seconds = 60.0 * minutes
        self.stopped = False
        self._began = time.perf_counter()

    def _on_training_start(self) -> None:
        self._began = time.perf_counter()

    def _on_step(self) -> bool:
        if time.perf_counter() - self._began >= self.seconds:
            self.stopped = True
            return False
        return True


class WholeUpdates(BaseCallback):
    """Ctrl-C and SIGTERM during a model's update (from a rollout's end to the next one's start:
    PPO's epochs over the rollout, SAC's gradient steps) are held until it ends, then stop the run,
    so that the model a stop saves holds every update it counts (a stop inside PPO's epochs left
    some of them done). A stop while the rollout is collected, an evaluation included, stops at once."""

    def __init__(self) -> None:
        super().__init__()
        self.stops = HeldStops()

    def _on_rollout_end(self) -> None:
        self.stops.hold()

    def _on_rollout_start(self) -> None:
        self.stops.release()

    def _on_training_end(self) -> None:
        self.stops.release()

    def _on_step(self) -> bool:
        return True
