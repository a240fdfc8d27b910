"""The settings of the PPO torque config that matter, one at a time, at the same wall time.

    python -m train.studies.ppo_sweep [--config configs/ppo_torque.yaml] [--minutes 9] [--jobs 2]
        [--rows shipped n_envs=64 ...] [--out runs/ppo_sweep] [--table docs/results/ppo_sweep.md]
    python -m train.studies.ppo_sweep --table-only --out runs/ppo_sweep --table docs/results/ppo_sweep.md

Each row is one ``puma-train`` run (seed 0) of the config with the row's ``--set`` overrides, in
``OUT/<row>``, stopped after ``--minutes`` of training (``max_minutes``); its ``total_steps`` is the
config's scaled by ``minutes / max_minutes``, so that the learning-rate schedule decays as far as in
a whole run. ``--jobs`` runs train at once (each with one torch thread). The table gives, per row,
the env steps reached, the steps per second and the validation position RMS of the last and of the
best evaluation (``eval.csv``: the 6 validation paths, deterministic policy). A folder that already
holds a finished row is read, not trained again. Rows compare fairly only when they ran at the same
time on the same machine: the machine's other load changes every row's steps per second.
"""

from __future__ import annotations

import math
import subprocess
import sys
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from types import MappingProxyType

from puma_env.files import file_path_problem
from puma_env.resources import configs_dir
from train.help_format import command_parser
from train.studies import print_and_write
from train.training.artifacts import RunPaths, read_eval_rows, run_seconds
from train.training.config import load_config

# name -> the --set overrides of the row (the shipped config itself: "shipped")
ROWS: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        "shipped": (),
        "n_envs=16": ("n_envs=16",),
        "n_envs=64": ("n_envs=64",),
        "n_steps=32": ("ppo.n_steps=32",),
        "n_steps=128": ("ppo.n_steps=128",),
        "n_epochs=5": ("ppo.n_epochs=5",),
        "n_epochs=20": ("ppo.n_epochs=20",),
        "log_std_init=-1": ("ppo.log_std_init=-1.0",),
        "log_std_init=-3": ("ppo.log_std_init=-3.0",),
        "normalize observation": ("normalize.observation=true",),
        "normalize observation and reward": ("normalize.observation=true", "normalize.reward=true"),
        "constant learning rate": ("ppo.learning_rate_schedule=constant",),
        "no plant ranges": ("env.payload_range=null", "env.friction_scale_range=null"),
        "error_observation_gain=1": ("env.error_observation_gain=1.0",),
        "error_observation_gain=10": ("env.error_observation_gain=10.0",),
    }
)
# The rows run by default: the batch size (n_envs), the rollout length, the epochs per rollout, the
# initial exploration noise, the observation normalization and the observed errors' gain, each
# against the shipped config.
DEFAULT_ROWS = (
    "shipped", "n_envs=64", "n_steps=128", "n_epochs=5", "log_std_init=-1", "normalize observation",
    "error_observation_gain=1", "error_observation_gain=10",
)  # fmt: skip


def folder_name(row: str) -> str:
    return row.replace(" ", "_").replace("=", "_")


def command(config: Path, row: str, minutes: float, out: Path) -> list[str]:
    """The ``puma-train`` command of a row, its budget cut to ``minutes``."""
    base = load_config(config)
    budget = base.max_minutes if base.max_minutes is not None else minutes
    steps = max(int(base.total_steps * minutes / budget), 1)
    overrides = [*ROWS[row], f"max_minutes={minutes:g}", f"total_steps={steps}", "seed=0"]
    cmd = [sys.executable, "-m", "train", str(config), *(f"--set={o}" for o in overrides)]
    return [*cmd, "--out", str(out / folder_name(row)), "-q"]


def train_row(config: Path, row: str, minutes: float, out: Path) -> int:
    folder = out / folder_name(row)
    if RunPaths(folder).model.is_file():
        return 0  # trained before: read it
    folder.mkdir(parents=True, exist_ok=True)
    with (folder / "train.log").open("ab") as log:
        return subprocess.run(command(config, row, minutes, out), stdout=log, stderr=log, check=False).returncode


def table(rows: Sequence[str], out: Path) -> str:
    lines = [
        "| setting (one change to the shipped config) | env steps | minutes | steps/s | "
        "validation RMS, last [mm] | best [mm] | best at [env steps] |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for row in rows:
        evals = read_eval_rows(RunPaths(out / folder_name(row)).eval_csv)
        if not evals:
            lines.append(f"| {row} | no evaluation | | | | | |")
            continue
        last = evals[-1]
        best = min(evals, key=lambda r: r.tracking_rms_mm)
        seconds = run_seconds(evals)[-1]
        rate = last.timesteps / seconds if seconds > 0 else float("nan")
        lines.append(
            f"| {row} | {last.timesteps} | {seconds / 60:.1f} | {rate:.0f} | {last.tracking_rms_mm:.3f} | "
            f"{best.tracking_rms_mm:.3f} | {best.timesteps} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.studies.ppo_sweep", __doc__)
    parser.add_argument(
        "--config", type=Path, default=configs_dir() / "ppo_torque.yaml", help="default: the shipped ppo_torque.yaml"
    )
    parser.add_argument("--minutes", type=float, default=9.0, help="training minutes per row (default 9)")
    parser.add_argument("--jobs", type=int, default=2, help="rows trained at once (default 2)")
    parser.add_argument(
        "--rows",
        nargs="+",
        choices=list(ROWS),
        default=list(DEFAULT_ROWS),
        metavar="ROW",
        help=f"the rows to run (default: {', '.join(DEFAULT_ROWS)}); all: {', '.join(ROWS)}",
    )
    parser.add_argument("--out", type=Path, default=Path("runs/ppo_sweep"), help="the rows' run folders")
    parser.add_argument("--table", type=Path, help="also write the table to this Markdown file")
    parser.add_argument("--table-only", action="store_true", help="train nothing: the table of the runs in --out")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.minutes) and args.minutes > 0) or args.jobs < 1:
        parser.error(f"--minutes must be > 0 and --jobs >= 1, got {args.minutes:g} and {args.jobs}")
    problem = None if args.table is None else file_path_problem("--table", args.table)
    if problem:
        parser.error(problem)  # before the rows train, not after
    if not args.table_only and not args.config.is_file():
        parser.error(f"--config {args.config}: no such file")
    if not args.table_only:
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            codes = list(pool.map(lambda row: train_row(args.config, row, args.minutes, args.out), args.rows))
        failed = [row for row, code in zip(args.rows, codes, strict=True) if code != 0]
        if failed:
            print(f"ppo_sweep: rows failed (see their train.log): {', '.join(failed)}", file=sys.stderr)
    text = table(args.rows, args.out)
    print_and_write(text, args.table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
