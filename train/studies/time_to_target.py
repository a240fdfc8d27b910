"""Wall time and env steps each training run took to reach a tracking target (from its eval.csv).

    python -m train.studies.time_to_target RUN_DIR [RUN_DIR ...] [--target-mm 5] [--target-mrad 50]

For each run folder of ``puma-train``: the first evaluation whose validation tracking RMS is at most
``--target-mm`` (and, with ``--target-mrad``, whose orientation RMS is at most that), with its env
steps and training wall time (``eval.csv``'s ``wall_s``), the best RMS reached and the steps per
second. Runs made at the same time on the same machine compare fairly; the machine's other load
changes the wall times of all of them.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path

import yaml

from train.training.artifacts import RunPaths, read_eval_rows


def summarize(run: Path, target_mm: float, target_mrad: float | None) -> dict[str, object]:
    rows = read_eval_rows(RunPaths(run).eval_csv)
    if not rows:
        raise ValueError(f"{run}: no evaluations in eval.csv")
    config = yaml.safe_load(RunPaths(run).config.read_text(encoding="utf-8"))
    hit = next(
        (
            r
            for r in rows
            if r.tracking_rms_mm <= target_mm and (target_mrad is None or r.orientation_rms_mrad <= target_mrad)
        ),
        None,
    )
    last = rows[-1]
    rate = last.timesteps / last.wall_s if last.wall_s > 0 else math.nan
    return {
        "run": run.as_posix(),
        "algorithm": config.get("algorithm", "sac"),
        "steps_to_target": hit.timesteps if hit else None,
        "minutes_to_target": hit.wall_s / 60.0 if hit else None,
        "best_rms_mm": min(r.tracking_rms_mm for r in rows),
        "last_rms_mm": last.tracking_rms_mm,
        "last_orientation_mrad": last.orientation_rms_mrad,
        "evaluated_steps": last.timesteps,
        "steps_per_s": rate,
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m train.studies.time_to_target", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--target-mm", type=float, default=5.0)
    parser.add_argument("--target-mrad", type=float, default=None)
    args = parser.parse_args(argv)
    target = f"≤ {args.target_mm:g} mm" + (f" and ≤ {args.target_mrad:g} mrad" if args.target_mrad else "")
    print(f"| run | algorithm | steps to {target} | minutes to target | best RMS [mm] | last RMS [mm] | "
          "last orientation [mrad] | steps evaluated | steps/s |")  # fmt: skip
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for run in args.runs:
        s = summarize(run, args.target_mm, args.target_mrad)
        reached = s["steps_to_target"] is not None
        steps = f"{s['steps_to_target']}" if reached else "not reached"
        minutes = f"{s['minutes_to_target']:.1f}" if reached else "–"
        print(f"| {s['run']} | {s['algorithm']} | {steps} | {minutes} | {s['best_rms_mm']:.2f} | "
              f"{s['last_rms_mm']:.2f} | {s['last_orientation_mrad']:.1f} | {s['evaluated_steps']} | "
              f"{s['steps_per_s']:.0f} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
