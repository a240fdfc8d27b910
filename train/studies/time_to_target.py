"""Wall time and env steps each training run took to reach a tracking target (from its eval.csv).

    python -m train.studies.time_to_target RUN_DIR [RUN_DIR ...] [--target-mm 5] [--target-mrad 50] [--out FILE.md]
    python -m train.studies.time_to_target policies/sac_torque/seeds/seed_* policies/ppo_torque/seeds/seed_* \\
        --target-mm 0.5 --out docs/results/time_to_target.md

For each run folder of ``puma-train`` (or a shipped policy's seed folder: its ``config.yaml`` and
``eval.csv``): the first evaluation whose validation tracking RMS is at most ``--target-mm`` (and,
with ``--target-mrad``, whose orientation RMS is at most that), with its env steps and training wall
time (``eval.csv``'s ``wall_s``), the best RMS reached and the steps per second; then one row per
algorithm: how many of its runs reached the target, the median minutes of those that did and the
median best RMS. Runs made at the same time on the same machine compare fairly; the machine's other
load changes the wall times of all of them. ``--out`` also writes both tables to a Markdown file.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from puma_env.files import file_path_problem
from train.help_format import command_parser
from train.studies import print_and_write
from train.training.artifacts import RunPaths, read_eval_rows, run_seconds


def summarize(run: Path, target_mm: float, target_mrad: float | None) -> dict[str, Any]:
    if not RunPaths(run).eval_csv.is_file():
        raise ValueError(f"{run}: no eval.csv (a puma-train run folder or a shipped seed folder holds one)")
    rows = read_eval_rows(RunPaths(run).eval_csv)
    if not rows:
        raise ValueError(f"{run}: no evaluations in eval.csv")
    if not RunPaths(run).config.is_file():
        raise ValueError(f"{run}: no config.yaml beside its eval.csv (it names the algorithm)")
    config = yaml.safe_load(RunPaths(run).config.read_text(encoding="utf-8"))
    hit = next(
        (
            r
            for r in rows
            if r.tracking_rms_mm <= target_mm and (target_mrad is None or r.orientation_rms_mrad <= target_mrad)
        ),
        None,
    )
    wall = run_seconds(rows)
    hit_s = wall[rows.index(hit)] if hit else None
    last, last_s = rows[-1], wall[-1]
    rate = last.timesteps / last_s if last_s > 0 else math.nan
    return {
        "run": run.as_posix(),
        "algorithm": config.get("algorithm", "sac"),
        "steps_to_target": hit.timesteps if hit else None,
        "minutes_to_target": hit_s / 60.0 if hit_s is not None else None,
        "best_rms_mm": min(r.tracking_rms_mm for r in rows),
        "last_rms_mm": last.tracking_rms_mm,
        "last_orientation_mrad": last.orientation_rms_mrad,
        "evaluated_steps": last.timesteps,
        "evaluated_minutes": last_s / 60.0,
        "steps_per_s": rate,
    }


def run_table(summaries: Sequence[dict[str, Any]], target: str) -> list[str]:
    lines = [
        f"| run | algorithm | steps to {target} | minutes to target | best RMS [mm] | last RMS [mm] | "
        "last orientation [mrad] | steps evaluated | steps/s |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in summaries:
        reached = s["steps_to_target"] is not None
        steps = f"{s['steps_to_target']}" if reached else "not reached"
        minutes = f"{s['minutes_to_target']:.1f}" if reached else "–"
        lines.append(
            f"| {s['run']} | {s['algorithm']} | {steps} | {minutes} | {s['best_rms_mm']:.3f} | "
            f"{s['last_rms_mm']:.3f} | {s['last_orientation_mrad']:.2f} | {s['evaluated_steps']} | "
            f"{s['steps_per_s']:.0f} |"
        )
    return lines


def algorithm_table(summaries: Sequence[dict[str, Any]], target: str) -> list[str]:
    """One row per algorithm, in the order the runs name them: runs at the target, the median
    minutes and steps of those that got there, the median best RMS and minutes trained."""
    lines = [
        f"| algorithm | runs at {target} | median minutes to target | median steps to target | "
        "median best RMS [mm] | median minutes trained |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for algorithm in dict.fromkeys(s["algorithm"] for s in summaries):
        runs = [s for s in summaries if s["algorithm"] == algorithm]
        hits = [s for s in runs if s["steps_to_target"] is not None]
        minutes = f"{statistics.median(s['minutes_to_target'] for s in hits):.1f}" if hits else "–"
        steps = f"{statistics.median(s['steps_to_target'] for s in hits):.0f}" if hits else "–"
        best = statistics.median(s["best_rms_mm"] for s in runs)
        trained = statistics.median(s["evaluated_minutes"] for s in runs)
        lines.append(f"| {algorithm} | {len(hits)} of {len(runs)} | {minutes} | {steps} | {best:.3f} | {trained:.1f} |")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.studies.time_to_target", __doc__)
    parser.add_argument("runs", nargs="+", type=Path, help="puma-train run folders or shipped seed folders")
    parser.add_argument(
        "--target-mm", type=float, default=5.0, help="validation tracking RMS target [mm] (default %(default)g)"
    )
    parser.add_argument("--target-mrad", type=float, default=None, help="also an orientation RMS target [mrad]")
    parser.add_argument("--out", type=Path, help="also write the tables to this Markdown file")
    args = parser.parse_args(argv)
    for option, value in (("--target-mm", args.target_mm), ("--target-mrad", args.target_mrad)):
        if value is not None and not (math.isfinite(value) and value > 0):
            parser.error(f"{option} must be a finite number > 0, got {value:g}")
    problem = None if args.out is None else file_path_problem("--out", args.out)
    if problem:
        parser.error(problem)
    target = f"≤ {args.target_mm:g} mm" + (f" and ≤ {args.target_mrad:g} mrad" if args.target_mrad else "")
    try:
        summaries = [summarize(run, args.target_mm, args.target_mrad) for run in args.runs]
    except (OSError, ValueError) as error:  # a folder that is no run, an eval.csv row that is not whole
        parser.error(str(error))
    text = "\n".join([*run_table(summaries, target), "", *algorithm_table(summaries, target)]) + "\n"
    print_and_write(text, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
