"""Run the benchmarks, print the table, write the JSON (atomically).

The command line (``--help`` says what each option does):

    python -m benchmarks [--quick] [--only SECTION ...] [--soak-steps N] [--json PATH]
"""

from __future__ import annotations

import os
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from train.help_format import command_parser

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"  # headless; must precede `import mujoco`

from benchmarks.config import FULL, QUICK, BenchConfig
from benchmarks.report import (
    evaluate_targets,
    json_path_problem,
    load_average,
    machine,
    missing_figures,
    table,
    write_json,
)

DEFAULT_JSON = Path(__file__).resolve().parent / "results.json"


SECTIONS: tuple[str, ...] = ("ceiling", "env_step", "closed_loop", "vector", "training", "memory", "eval")


def run(cfg: BenchConfig, mode: str, log: Any = None, only: tuple[str, ...] = SECTIONS) -> dict[str, Any]:
    """The benchmarks of ``only`` in one process (the memory one and puma-eval's in children), in a
    fixed order; each section's start and end are logged to ``log`` (None: ``sys.stderr`` as it is
    at the call)."""
    log = sys.stderr if log is None else log
    from benchmarks.closed_loop import closed_loop
    from benchmarks.evaluation import evaluation
    from benchmarks.memory import memory
    from benchmarks.physics import ceiling, env_step
    from benchmarks.training import training
    from benchmarks.vector import vector

    results: dict[str, Any] = {
        "meta": {
            "mode": mode,
            "started": datetime.now(UTC).isoformat(timespec="seconds"),
            "load_average_start": load_average(),
            "config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(cfg).items()},
            "machine": machine(),
        }
    }
    sections = (
        ("ceiling", ceiling),
        ("env_step", env_step),
        ("closed_loop", closed_loop),
        ("vector", vector),
        ("training", training),
        ("memory", memory),
        ("eval", evaluation),
    )
    for name, fn in sections:
        if name not in only:
            continue
        t0 = time.perf_counter()
        print(f"[benchmarks] {name} ...", file=log, flush=True)
        results[name] = fn(cfg)
        print(f"[benchmarks] {name} done in {time.perf_counter() - t0:.1f} s", file=log, flush=True)
    if "env_step" in results and "training" in results:
        step_us = results["env_step"]
        training_results = results["training"]
        for env in ("pumatrack", "reacher"):
            # Fraction of SAC's learning-phase time that is env.step (the env's own step time, measured above).
            training_results[f"{env}_env_share"] = (
                training_results[f"{env}_learning_steps_per_s"] * step_us[f"{env}_us_per_step"] * 1e-6
            )
    results["meta"]["load_average_end"] = load_average()
    results["meta"]["finished"] = datetime.now(UTC).isoformat(timespec="seconds")
    results["targets"] = evaluate_targets(results)
    return results


def default_json(only: tuple[str, ...], quick: bool) -> Path:
    """The file a run writes without ``--json``: ``results.json`` for the full run of every section;
    a section's run has its own, so the full run's file stays whole, and a quick run's name says so,
    so that a smoke run never replaces the measured file the docs read."""
    parts = ["results", *(["quick"] if quick else []), *only]
    return DEFAULT_JSON.with_name("-".join(parts) + ".json")


def run_sections_alone(sections: tuple[str, ...]) -> int:
    """``python -m benchmarks.MODULE [OPTION ...]``, a section module run alone: its sections, as
    ``python -m benchmarks --only SECTION ... [OPTION ...]`` runs them."""
    return main(["--only", *sections, *sys.argv[1:]])


def main(argv: list[str] | None = None) -> int:
    parser = command_parser("python -m benchmarks", __doc__)
    parser.add_argument(
        "--quick",
        action="store_true",
        help="small sizes (about a minute in all): a smoke run, every figure, no rate to quote",
    )
    parser.add_argument(
        "--soak-steps", type=int, default=None, help=f"steps of the RSS soak (default {FULL.soak_steps:,} in full mode)"
    )
    parser.add_argument(
        "--json",
        type=Path,
        default=None,
        help="output file (default: benchmarks/results.json of the checkout; results-SECTION.json with --only; "
        "with --quick, results-quick.json or results-quick-SECTION.json, so a smoke run never replaces a "
        "measured run's file; a quick or partial run given benchmarks/results.json is refused)",
    )
    parser.add_argument(
        "--only", nargs="+", choices=SECTIONS, metavar="SECTION", help=f"run only these sections: {', '.join(SECTIONS)}"
    )
    args = parser.parse_args(argv)
    only = tuple(args.only) if args.only else SECTIONS
    cfg = QUICK if args.quick else FULL
    if args.soak_steps is not None:
        if "memory" not in only:
            parser.error(f"--soak-steps sets the memory section's soak, which --only {' '.join(only)} leaves out")
        if args.soak_steps < 1:
            parser.error(f"--soak-steps must be a whole number >= 1, got {args.soak_steps}")
        cfg = cfg.with_soak_steps(args.soak_steps)
    partial = args.quick or set(only) != set(SECTIONS)
    if args.json is None:
        args.json = default_json(only if args.only else (), args.quick)
    elif partial and args.json.resolve() == DEFAULT_JSON.resolve():
        what = "a quick run" if args.quick else f"a run of {', '.join(only)} alone"
        parser.error(
            f"--json {args.json}: that is the full run's file, which the docs read; {what} writes "
            f"{default_json(only if args.only else (), args.quick).name} without --json"
        )
    unwritable = json_path_problem(args.json)
    if unwritable:
        parser.error(unwritable)  # before minutes of measurement, not after them
    try:
        results = run(cfg, "quick" if args.quick else "full", only=only)
    except KeyboardInterrupt:
        print("python -m benchmarks: interrupted; nothing written", file=sys.stderr)
        return 130
    write_json(args.json, results)
    print(table(results))
    print(f"\nwritten to {args.json}")
    missing = missing_figures(results)
    if missing:
        print(f"missing figures: {', '.join(missing)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
