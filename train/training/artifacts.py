"""Files of a training run: atomic writes, checkpoints, the evaluation CSV and the learning curve.

Layout of an output folder::

    .lock                            held by the run using the folder (``out_dir.RunLock``)
    config.yaml                      the resolved config
    model.zip                        the model at the end of the run, also after Ctrl-C (SB3 ``SAC.save``)
    eval.csv                         one row per evaluation (``EVAL_COLUMNS``)
    learning_curve.png               tracking RMS [mm] (log) and episode length vs steps
    best/best_model.zip              the model of the evaluation with the highest return
    checkpoints/sac_<N>_steps.zip    checkpoints, N = env steps
    checkpoints/sac_replay_buffer_<N>_steps.pkl   the replay buffer of the latest checkpoint only
    vecnormalize.pkl                 with ``normalize``: the ``VecNormalize`` statistics of model.zip,
                                     likewise best/vecnormalize.pkl and checkpoints/sac_vecnormalize_<N>_steps.pkl
    tb/SAC_<k>/                      TensorBoard logs (PPO_<k> for PPO ...)

Every model, buffer, config and figure is written to a temporary name in its folder and then
moved over the final name with ``os.replace``, so an interrupted run never leaves a partial file
under a final name (only a stray ``.<name>.*.tmp*`` file at worst). The lock and the checks a
run makes of the folder before it trains are ``train.training.out_dir``'s.
"""

from __future__ import annotations

import csv
import importlib.util
import math
import os
import re
from collections.abc import Sequence
from dataclasses import astuple, dataclass, fields
from pathlib import Path
from typing import Any

from puma_env.files import atomic_write
from train.algorithms import vec_normalize_file

CHECKPOINT_PREFIX = "sac"
_CHECKPOINT_RE = re.compile(rf"^{CHECKPOINT_PREFIX}_(\d+)_steps\.zip$")


@dataclass(frozen=True)
class RunPaths:
    """The files of one output folder (see the module docstring)."""

    root: Path

    @property
    def config(self) -> Path:
        return self.root / "config.yaml"

    @property
    def model(self) -> Path:
        return self.root / "model.zip"

    @property
    def eval_csv(self) -> Path:
        return self.root / "eval.csv"

    @property
    def lock(self) -> Path:
        return self.root / ".lock"

    @property
    def learning_curve(self) -> Path:
        return self.root / "learning_curve.png"

    @property
    def best_model(self) -> Path:
        return self.root / "best" / "best_model.zip"

    @property
    def checkpoints(self) -> Path:
        return self.root / "checkpoints"

    @property
    def tensorboard(self) -> Path:
        return self.root / "tb"

    def checkpoint(self, steps: int) -> Path:
        return self.checkpoints / f"{CHECKPOINT_PREFIX}_{steps}_steps.zip"

    def replay_buffer(self, steps: int) -> Path:
        return self.checkpoints / f"{CHECKPOINT_PREFIX}_replay_buffer_{steps}_steps.pkl"


def save_model(model: Any, path: Path) -> Path:
    """``model.save`` (SB3) to ``path`` atomically, and the ``VecNormalize`` statistics of its env,
    when it has one, to ``train.algorithms.vec_normalize_file(path)`` (first: a model file never
    stands beside older statistics than its own)."""
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None:
        atomic_write(vec_normalize_file(path), lambda tmp: vec_normalize.save(tmp))
    return atomic_write(path, lambda tmp: model.save(tmp))


def save_checkpoint(model: Any, paths: RunPaths, replay_buffer: bool) -> Path:
    """Checkpoint ``model`` at its step count; with ``replay_buffer`` also its buffer, dropping older
    ones. The buffer is written first and the older ones dropped last: a checkpoint's model file
    implies its buffer, so a Ctrl-C between the two leaves the previous checkpoint whole."""
    steps = int(model.num_timesteps)
    buffered = replay_buffer and getattr(model, "replay_buffer", None) is not None
    kept = atomic_write(paths.replay_buffer(steps), lambda tmp: model.save_replay_buffer(tmp)) if buffered else None
    checkpoint = save_model(model, paths.checkpoint(steps))
    if kept is not None:  # a buffer is as large as the run's memory (100s of MB): keep only the newest
        for old in paths.checkpoints.glob(f"{CHECKPOINT_PREFIX}_replay_buffer_*_steps.pkl"):
            if old != kept:
                old.unlink(missing_ok=True)
    return checkpoint


@dataclass(frozen=True)
class Checkpoint:
    steps: int
    model: Path
    replay_buffer: Path | None
    vec_normalize: Path | None = None


def latest_checkpoint(paths: RunPaths) -> Checkpoint | None:
    """The checkpoint with the highest step count in ``paths.checkpoints`` (None if there is none)."""
    found = []
    if paths.checkpoints.is_dir():
        for entry in paths.checkpoints.iterdir():
            match = _CHECKPOINT_RE.match(entry.name)
            if match:
                found.append((int(match.group(1)), entry))
    if not found:
        return None
    steps, model = max(found)
    buffer, stats = paths.replay_buffer(steps), vec_normalize_file(model)
    return Checkpoint(steps, model, buffer if buffer.is_file() else None, stats if stats.is_file() else None)


def before_first_checkpoint(paths: RunPaths) -> str | None:
    """What to do with a folder that holds no checkpoint but files of a run (``eval.csv``,
    ``model.zip``), as a kill after an evaluation and before the first checkpoint leaves; None when
    it holds neither."""
    if not (paths.eval_csv.exists() or paths.model.exists()):
        return None
    return (
        f"it ended before its first checkpoint, so there is nothing to continue: remove {str(paths.root)!r} "
        "to start it again there, or pass --out DIR for a new run"
    )


def resumable_checkpoint(paths: RunPaths, total_steps: int | None = None) -> Checkpoint:
    """The checkpoint ``--resume`` continues, or a ``ValueError`` saying there is none, or that
    ``total_steps`` (the resumed config's) is below its step count: the run has trained more."""
    checkpoint = latest_checkpoint(paths)
    if checkpoint is None:
        advice = before_first_checkpoint(paths)
        where = f"--resume: no checkpoint sac_<N>_steps.zip in {str(paths.checkpoints)!r}"
        raise ValueError(where if advice is None else f"{where}: {advice}")
    if total_steps is not None and total_steps < checkpoint.steps:
        raise ValueError(
            f"--resume: total_steps {total_steps} is below the {checkpoint.steps} steps the run in "
            f"{str(paths.root)!r} has trained (checkpoints/{checkpoint.model.name}); set it to at least "
            f"{checkpoint.steps}"
        )
    return checkpoint


# --- evaluation CSV --------------------------------------------------------------------------------


@dataclass(frozen=True)
class EvalRow:
    """One evaluation: env steps so far, mean return and length of the episodes, the mean over
    the episodes of each one's position RMS [mm] (over the steps it survived), the largest error,
    the mean of each one's orientation RMS [mrad] and torque variation Sigma|delta tau| [Nm] (as
    ``puma-eval`` defines it), and the training's wall time [s] when the evaluation began (in the
    run that wrote the row: a resumed run counts from its own start). Files of the first five
    columns read with NaN in the other three."""

    timesteps: int
    mean_return: float
    mean_length: float
    tracking_rms_mm: float
    max_error_mm: float
    orientation_rms_mrad: float = math.nan
    torque_variation_nm: float = math.nan
    wall_s: float = math.nan


EVAL_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(EvalRow))
_FIRST_EVAL_COLUMNS = EVAL_COLUMNS[:5]  # the columns of older files


def _cells(row: EvalRow) -> list[str]:
    return [repr(v) if isinstance(v, float) else str(v) for v in astuple(row)]


def append_eval_row(path: Path, row: EvalRow) -> None:
    """Append one row (header first if the file is new), flushed to disk before returning."""
    new = not path.is_file() or path.stat().st_size == 0
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        if new:
            writer.writerow(EVAL_COLUMNS)
        writer.writerow(_cells(row))
        stream.flush()
        os.fsync(stream.fileno())


def run_seconds(rows: Sequence[EvalRow]) -> list[float]:
    """Each evaluation's wall time since the run began [s]: ``eval.csv``'s ``wall_s`` starts again at
    0 in a resumed run, so each part adds the clock its part before ended at (at that part's last
    evaluation: the time from it to the stop is not in the file)."""
    wall_s, offset, seconds = [r.wall_s for r in rows], 0.0, []
    for k, value in enumerate(wall_s):
        if k and value < wall_s[k - 1]:  # a resume: its clock restarted
            offset += wall_s[k - 1]
        seconds.append(offset + value)
    return seconds


def read_eval_rows(path: Path) -> list[EvalRow]:
    """The rows of an evaluation CSV (empty if it does not exist); a ``ValueError`` naming the file
    and line for a row that is not whole."""
    return parse_eval_rows(path)[0]


def parse_eval_rows(path: Path, drop_torn_last: bool = False) -> tuple[list[EvalRow], bool]:
    """The rows of an evaluation CSV as ``read_eval_rows`` reads them, except, with
    ``drop_torn_last``, a last row that is not whole (what a run killed while appending it leaves),
    which is left out; and whether it was."""
    if not path.is_file():
        return [], False
    with path.open(newline="", encoding="utf-8") as stream:
        reader = csv.reader(stream)
        header = next(reader, [])
        names = tuple(header)
        if names and names not in (EVAL_COLUMNS, _FIRST_EVAL_COLUMNS):
            raise ValueError(f"{path}: expected the columns {list(EVAL_COLUMNS)}, got {header}")
        lines = [(reader.line_num, cells) for cells in reader if cells]  # blank lines are no rows
    rows = []
    for k, (number, cells) in enumerate(lines):
        try:
            if len(cells) != len(names):
                raise ValueError(f"{len(cells)} cells")
            rows.append(EvalRow(int(cells[0]), *(float(c) for c in cells[1:])))
        except ValueError:
            if drop_torn_last and k == len(lines) - 1:
                return rows, True
            raise ValueError(
                f"{path}: line {number} is not a whole evaluation row of {len(names)} numbers: {','.join(cells)!r}"
            ) from None
    return rows, False


def write_eval_rows(path: Path, rows: list[EvalRow]) -> None:
    """Rewrite an evaluation CSV atomically with ``rows``."""

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="", encoding="utf-8") as stream:
            writer = csv.writer(stream)
            writer.writerow(EVAL_COLUMNS)
            writer.writerows(_cells(row) for row in rows)

    atomic_write(path, write)


# --- learning curve --------------------------------------------------------------------------------


def plotting_available() -> bool:
    """Whether the learning curve can be drawn: matplotlib (the ``plot`` extra) is installed. It
    imports the figure module too, so a training that calls this first never imports it during an
    evaluation, where a Ctrl-C would leave it half-imported for the run's last drawing."""
    if importlib.util.find_spec("matplotlib") is None:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.figure

    return True


def plot_learning_curve(rows: list[EvalRow], path: Path, title: str = "") -> Path | None:
    """Tracking RMS [mm] (log scale), orientation RMS [mrad] (log scale, when recorded) and episode
    length vs env steps, as a PNG written atomically; None, drawing nothing, without matplotlib."""
    if not plotting_available():
        return None
    from matplotlib.figure import Figure  # no pyplot: no global figure state

    # Fixed margins, wide enough for two-line labels beside log ticks such as 4 x 10^-2: a layout
    # engine would measure every label first, doubling a redraw that every evaluation makes.
    fig = Figure(figsize=(7.0, 6.5))
    fig.subplots_adjust(left=0.16, right=0.96, top=0.94, bottom=0.08, hspace=0.12)
    ax_rms, ax_ori, ax_len = fig.subplots(3, 1, sharex=True, height_ratios=(2, 1.3, 1))
    steps = [r.timesteps for r in rows]
    rms = [r.tracking_rms_mm for r in rows]
    positive = [v for v in rms if v > 0 and math.isfinite(v)]
    ax_rms.plot(steps, rms, "o-", label="position RMS")
    ax_rms.plot(steps, [r.max_error_mm for r in rows], "x:", color="gray", label="max error")
    if positive:
        ax_rms.set_yscale("log")
    ax_rms.set_ylabel("tracking error [mm]")
    ax_rms.grid(True, which="both", alpha=0.3)
    ax_rms.legend(loc="best")  # where it covers the fewest points and lines: "upper right" hid the max error
    ax_rms.set_title(title or f"{path.parent.name}: evaluations (deterministic policy)")
    orientation = [r.orientation_rms_mrad for r in rows]
    ax_ori.plot(steps, orientation, "o-", color="C2")
    if any(v > 0 and math.isfinite(v) for v in orientation):
        ax_ori.set_yscale("log")
    ax_ori.set_ylabel("orientation RMS\n[mrad]")
    ax_ori.grid(True, which="both", alpha=0.3)
    ax_len.plot(steps, [r.mean_length for r in rows], "o-", color="C1")
    ax_len.set_ylabel("episode length\n[steps]")
    ax_len.set_xlabel("env steps")
    ax_len.grid(True, alpha=0.3)
    if not rows:
        ax_rms.text(0.5, 0.5, "no evaluation yet", transform=ax_rms.transAxes, ha="center")
    fig.align_ylabels((ax_rms, ax_ori, ax_len))
    return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=100, format="png"))
