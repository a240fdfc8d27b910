"""``puma-eval``: run controllers x scenarios x seeds on ``PumaTrack-v0`` and score them.

With no arguments: the analytic baselines and any shipped learned policy on the default scenarios
(the MPC only on C4 and C1, the policy trained for a tracker only on the course simulator's
scenarios: ``specs.DEFAULT_RUN_SCENARIOS``), one seed;
prints a summary (one line per controller, ``train.evaluation.summary``) and writes
scorecard.json / .csv / .md and the lab's figures to a fresh folder
``runs/eval-YYYYmmdd-HHMMSS``. ``puma-eval --help`` lists the names.

This module is the command line only. The parts, by concern: ``train.evaluation.selection``
(which controllers and scenarios a run plays), ``train.evaluation.specs`` (controllers by name,
learned policies and their configs), ``train.evaluation.user_controllers`` (``MODULE:ATTR``),
``train.evaluation.episodes`` (one batch per controller), ``train.evaluation.batches`` (every
batch of a run, on two cores), ``train.evaluation.figure_runs`` (the runs behind the seed's
figures), ``train.evaluation.video`` (``--video``), ``train.evaluation.scenarios`` and
``train.evaluation.scorecard`` (what is run, how it is scored), ``train.evaluation.progress``
(stderr).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import os
import sys
import textwrap
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from puma_env import memory
from puma_env.validation import whole_rule
from train.evaluation import run_size
from train.evaluation.batches import WorkerLost, evaluate, load_policies, one_torch_thread
from train.evaluation.custom_scenarios import PlantOptions, compose
from train.evaluation.figure_runs import draw_figures, remove_earlier_figures
from train.evaluation.progress import Progress
from train.evaluation.run_folder import given_path, output_folder, video_target
from train.evaluation.scenarios import DEFAULT_SCENARIOS, SCENARIOS, Scenario
from train.evaluation.scorecard import to_json, write_scorecard
from train.evaluation.selection import default_run_controllers, names_of, select_controllers, select_scenarios
from train.evaluation.specs import (
    BASELINES,
    DEFAULT_RUN_SCENARIOS,
    POLICIES_DIR,
    ControllerSpec,
    UsageError,
    discover_policies,
    model_archive,
    policy_spec,
    sb3_available,
)
from train.evaluation.summary import format_summary, terminal_width
from train.evaluation.video import check_video_path, video_scenario, write_video
from train.help_format import WrappedRawFormatter
from train.launch import EVAL_INTERRUPTED


def _epilog(shipped: Sequence[ControllerSpec]) -> str:
    sac = ", ".join(s.name for s in shipped) or f"none shipped yet (looked for {POLICIES_DIR}/<name>/model.zip)"
    only = "; ".join(f"{name} only on {', '.join(names)}" for name, names in DEFAULT_RUN_SCENARIOS.items())
    lines = ["controllers:", f"  baselines: {', '.join(BASELINES)}", f"  learned policies (SAC, PPO): {sac}"]
    lines += ["  on a robot model: NAME@MODEL, MODEL seed, pumasim or a model file (osc@pumasim, ppo_torque@pumasim)"]
    lines += ["  your own: MODULE:ATTR or path/to/file.py:ATTR (train/evaluation/user_controllers.py)", "scenarios:"]
    width = max(len(name) for name in SCENARIOS)
    lines += [f"  {s.name:<{width}}  {s.description}" for s in SCENARIOS.values()]
    lines += [
        f"default: all controllers on {', '.join(DEFAULT_SCENARIOS)}, seed 0, and the lab's figures;",
        f"  {only} (everywhere with --controllers NAME)",
        "  (python -m benchmarks --only eval times the runs on your machine)",
        "metrics: see train/evaluation/scorecard.py; errors are measured after every env step (not at reset)",
    ]
    return "\n".join(lines)


def build_parser(shipped: Sequence[ControllerSpec] = ()) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="puma-eval",
        description="Score controllers on PumaTrack-v0 scenarios (scorecard JSON/CSV/Markdown) and draw "
        "the lab report's figures.",
        epilog=_epilog(shipped),
        formatter_class=WrappedRawFormatter,
    )
    parser.add_argument(
        "--controllers",
        nargs="+",
        action="extend",
        metavar="NAME",
        help="controllers to run, space- or comma-separated: built-in names and MODULE:ATTR / file.py:ATTR "
        "of your own (default: all baselines and found learned policies)",
    )
    parser.add_argument(
        "--scenarios",
        nargs="+",
        action="extend",
        metavar="NAME",
        help=f"scenarios, space- or comma-separated, or 'all' (default: {', '.join(DEFAULT_SCENARIOS)})",
    )
    seeds = parser.add_mutually_exclusive_group()
    seeds.add_argument(
        "--seeds", nargs="+", action="extend", type=int, metavar="SEED", help="env reset seeds (default: 0)"
    )
    seeds.add_argument(
        "--n-seeds",
        type=int,
        metavar="N",
        help="seeds 0 .. N-1 (a run whose episode logs alone exceed the memory available is refused before it starts)",
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        help="output folder (default: a new runs/eval-YYYYmmdd-HHMMSS; an existing folder given here "
        "is written into, each file replaced atomically, and an earlier run's figures this run does not "
        "draw are removed)",
    )
    parser.add_argument(
        "--policy",
        "--sac",
        dest="policy",
        action="append",
        default=[],
        metavar="PATH",
        help="a SB3 model.zip (SAC, PPO, TQC, CrossQ), or the puma-train run or policy folder holding one, to "
        "add (repeatable; --sac is an older name of it); named after its folder (a run's best/best_model.zip: "
        "RUN.best, a checkpoint checkpoints/sac_N_steps.zip: RUN.sac_N_steps); config.yaml beside it gives the "
        "algorithm and the action mode, vecnormalize.pkl beside it the observation normalization",
    )
    parser.add_argument(
        "--video",
        metavar="PATH",
        help="also write a .gif (or .mp4 with an ffmpeg backend) of OSC (else the first controller) "
        "on the first scenario, 25 fps, 320x240; a relative PATH lies in the output folder (software "
        "rendering draws each frame on the CPU: C4's 20 s are 500 frames)",
    )
    parser.add_argument(
        "--trajectory",
        action="append",
        default=[],
        metavar="PATH_OR_PRESET",
        help="also score this trajectory (repeatable): a config file in the configs/trajectories/*.yaml format "
        "or a task-space preset name; the row is named after it; with no --scenarios only these run",
    )
    plant = parser.add_argument_group("plant", "Applies to every scenario of the run; its name says so.")
    plant.add_argument("--payload", type=float, metavar="KG", help="point mass at the tool tip [kg]")
    plant.add_argument("--friction-scale", type=float, metavar="S", help="plant friction x S (viscous and Coulomb)")
    plant.add_argument(
        "--torque-noise",
        type=float,
        metavar="STD",
        help="Gaussian torque noise, std as a fraction of each joint's limit (the torque_noise scenario: 0.02)",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print the scorecard as JSON on stdout (only JSON; the run folder is written as always)",
    )
    drawn = parser.add_mutually_exclusive_group()
    drawn.add_argument(
        "--figures",
        action="store_true",
        help="draw the lab's figures even in a run restricted by --controllers, --scenarios or --trajectory "
        "(which otherwise draws only the comparison figure of what it ran)",
    )
    drawn.add_argument("--no-figures", action="store_true", help="draw no figure")
    parser.add_argument(
        "--no-progress", action="store_true", help="no progress on stderr (there is none when stderr is not a terminal)"
    )
    return parser


def policy_lines(spec: ControllerSpec, width: int) -> list[str]:
    """The line naming a learned policy, its path on a line of its own when the line would pass
    ``width`` (a path is there to be copied, so it is never cut)."""
    line = f"learned policy {spec.describe()}"
    head, _, path = line.rpartition(", ")
    return [line] if len(line) <= width else [f"{head},", f"    {path}"]


@contextlib.contextmanager
def _stdout_to_stderr(enabled: bool) -> Iterator[None]:
    """In --json mode nothing but the JSON may reach stdout (libraries print, too)."""
    if not enabled:
        yield
        return
    with contextlib.redirect_stdout(sys.stderr):
        yield


def draws_lab_figures(args: argparse.Namespace) -> bool:
    """The lab's figures: in the default run and with ``--figures``; a run restricted by
    ``--controllers``, ``--scenarios`` or ``--trajectory`` draws only its comparison figure."""
    restricted = args.controllers is not None or args.scenarios is not None or bool(args.trajectory)
    return args.figures or not restricted


def run_plan(
    args: argparse.Namespace, shipped: Sequence[ControllerSpec]
) -> tuple[list[ControllerSpec], list[Scenario], Sequence[int], list[str]]:
    """What ``puma-eval ARGS`` plays: its controllers, scenarios (on the plant options given) and
    seeds, and the notes on what it leaves out; UsageError for arguments it cannot play."""
    extra = [policy_spec(model_archive(p)) for p in args.policy]
    specs, notes = select_controllers(names_of(args.controllers), shipped, extra, sb3_available())
    plant = PlantOptions(args.payload, args.friction_scale, args.torque_noise)
    named = [] if args.trajectory and args.scenarios is None else select_scenarios(names_of(args.scenarios))
    scenarios = compose(named, args.trajectory, plant)
    if args.controllers is None:
        specs, left_out = default_run_controllers(specs, scenarios)
        notes += left_out
    seeds: Sequence[int]
    if args.n_seeds is not None:
        if args.n_seeds < 1:
            raise UsageError(f"--n-seeds must be {whole_rule(1)}, got {args.n_seeds}")
        seeds = range(args.n_seeds)  # not a list: sized before it runs, however large
    else:
        seeds = list(dict.fromkeys(args.seeds or [0]))
        if any(s < 0 for s in seeds):
            raise UsageError(f"--seeds must each be {whole_rule(0)}, got {seeds}")
    return specs, scenarios, seeds, notes


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; 0 when done, 2 on a bad command line or a write that fails, 1 when a second
    process is lost or the lines printed before the run meet a reader gone away (``ReaderGone``;
    one line on stderr each), 130 when interrupted."""
    try:
        code = _main(argv)
        sys.stdout.flush()  # the summary, buffered: a reader gone away shows here, not at the exit
        return code
    except BrokenPipeError:  # the reader went away (`puma-eval | head`) after the run: the files are written
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no error at exit's flush
        return 0
    except ReaderGone:  # before the run: nothing was run
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        print(
            "puma-eval: error: the reader of its output went away before the run began; nothing was run",
            file=sys.stderr,
        )
        return 1
    except KeyboardInterrupt:  # the run and what follows it handle their own: this one came before
        print(EVAL_INTERRUPTED, file=sys.stderr)
        return 130


class ReaderGone(Exception):
    """The lines printed before the run (notes, the learned policies) met a closed stdout
    (``puma-eval | head -0``): nothing was run. A run that prints nothing before it finds a reader
    gone only at its summary, after its files are written (exit 0)."""


def _main(argv: Sequence[str] | None) -> int:
    shipped, discovery_notes = discover_policies()
    args = build_parser(shipped).parse_args(argv)
    say: Callable[[str], None] = (lambda m: print(m, file=sys.stderr)) if args.json else print
    try:
        specs, scenarios, seeds, notes = run_plan(args, shipped)
        out_arg, video = given_path("--out", args.out, "folder"), given_path("--video", args.video, "file")
        if video is not None:
            check_video_path(video)
        if not specs:
            raise UsageError("no controller left to run")
        if (problem := run_size.size_problem(specs, scenarios, len(seeds), memory.available_memory())) is not None:
            raise UsageError(problem)
        figures = not args.no_figures
        if figures and importlib.util.find_spec("matplotlib") is None:
            notes.append("matplotlib is not installed (pip install 'puma-env[plot]'): skipping the figures")
            figures = False
        folder = output_folder(out_arg)
        if video is not None:
            folder.check_writable(video_target(video, folder.path), "--video")
    except UsageError as error:
        print(f"puma-eval: error: {error}", file=sys.stderr)
        return 2
    out, width = folder.path, terminal_width()
    try:
        for note in [*discovery_notes, *notes]:
            say(note)
        for spec in specs:
            if spec.kind == "learned":
                for line in policy_lines(spec, width):
                    say(line)
        sys.stdout.flush()  # what a reader gets before the run: a reader gone away stops it here
    except BrokenPipeError:
        folder.remove_if_empty()
        raise ReaderGone from None
    except KeyboardInterrupt:
        folder.remove_if_empty()
        raise

    start = time.perf_counter()
    progress = Progress(enabled=not args.no_progress)
    written: list[Path] = []
    try:
        with _stdout_to_stderr(args.json), progress:
            records, logs = evaluate(specs, scenarios, seeds, progress=progress)
            written += write_scorecard(out, records).values()
            if figures:
                for figure in draw_figures(out, specs, scenarios, seeds[0], logs, draws_lab_figures(args), progress):
                    written.append(figure)
            if video is not None:
                video_spec = next((s for s in specs if s.name == "osc"), specs[0])
                target = video_target(video, out)
                with one_torch_thread(video_spec.kind == "learned"):
                    model = load_policies([video_spec]).get(video_spec.name)
                    scenario = video_scenario(scenarios[0])
                    written.append(write_video(target, video_spec, scenario, seeds[0], model, progress))
    except (UsageError, OSError) as error:  # a user's controller that breaks the protocol; a write that fails
        folder.remove_if_empty()
        print(f"puma-eval: error: {folder.describe(error)}", file=sys.stderr)
        return 2
    except WorkerLost as error:  # not the command line's fault: exit 1
        folder.remove_if_empty()
        print(f"puma-eval: error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        folder.remove_if_empty()
        kept = f"wrote {', '.join(p.name for p in written)} to {out} before" if written else "nothing written"
        print(f"puma-eval: interrupted; {kept}", file=sys.stderr)
        return 130
    try:
        removed = remove_earlier_figures(out, written)
    except OSError as error:
        print(f"puma-eval: error: {folder.describe(error)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        removed = []  # an earlier run's figures may be left: this run's files are all written
    try:
        _report(records, written, out, time.perf_counter() - start, removed, args.json, width, say)
    except KeyboardInterrupt:
        print(f"puma-eval: interrupted after the run; its {len(written)} files are written to {out}", file=sys.stderr)
        return 130
    return 0


def _report(
    records: Sequence[Mapping[str, Any]],
    written: list[Path],
    out: Path,
    elapsed: float,
    removed: list[str],
    as_json: bool,
    width: int,
    say: Callable[[str], None],
) -> None:
    """The run's summary (or its JSON) on stdout, and where its files are."""
    scorecard = out / "scorecard.md"
    if as_json:
        sys.stdout.write(to_json(records))
        sys.stdout.flush()
    else:
        print(format_summary(records, str(scorecard), width), end="")
    inside = [p.name for p in written if p.parent.resolve() == out.resolve()]
    elsewhere = [str(p) for p in written if p.parent.resolve() != out.resolve()]
    say(f"wrote {len(written)} files in {elapsed:.1f} s to {out}:")
    say(textwrap.fill(", ".join(inside), width=width, initial_indent="  ", subsequent_indent="  "))
    for path in elsewhere:
        say(f"  and {path}")
    if removed:
        say(textwrap.fill(f"removed an earlier run's {', '.join(removed)}: not drawn by this run", width=width))


if __name__ == "__main__":
    sys.exit(main())
