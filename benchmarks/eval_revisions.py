"""``puma-eval`` at two (or more) revisions, timed in alternating fresh processes.

    python -m benchmarks.eval_revisions --revisions REV REV [REV ...] [--rounds R] [--args="ARGS"]

For comparing code changes to the main job: on a shared machine its wall time drifts by 1.5-2 x
within a day, more than most changes move it, so one revision's time from one hour against
another's from the next says little. Each revision is checked out into a temporary git worktree
(``benchmarks.revisions``) and ``python -m train.evaluation ARGS`` (default: ``--no-figures``)
runs once per round at each revision in turn, from an empty folder, its ``PYTHONPATH`` the
worktree, as ``benchmarks.evaluation.run_seconds`` times a user's run. Printed: every run's wall
time, the median per revision and, per round, each later revision's time over the first's.
"""

from __future__ import annotations

import os
import shlex
import statistics
import sys
from collections.abc import Sequence

from benchmarks.evaluation import add_args_option, parsed_batches, run_seconds
from benchmarks.revisions import comparison_problem, worktrees
from train.help_format import command_parser


def compare(revisions: Sequence[str], rounds: int, args: Sequence[str]) -> dict[str, list[float]]:
    """Per revision, the wall time of ``puma-eval ARGS`` in each round [s], rounds alternating."""
    times: dict[str, list[float]] = {rev: [] for rev in revisions}
    with worktrees(revisions, "eval-revisions-") as (_, trees):
        for r in range(rounds):
            for rev, tree in zip(revisions, trees, strict=True):
                seconds = run_seconds(args, {"PYTHONPATH": str(tree)})
                times[rev].append(seconds)
                print(f"round {r + 1}/{rounds}  {rev:>12}  {seconds:6.1f} s", flush=True)
    return times


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m benchmarks.eval_revisions", __doc__)
    what = "git revisions to compare (two or more)"
    parser.add_argument("--revisions", nargs="+", required=True, metavar="REV", help=what)
    parser.add_argument("--rounds", type=int, default=4, help="runs per revision, alternating (default 4)")
    add_args_option(parser)
    parsed = parser.parse_args(argv)
    args = shlex.split(parsed.args)
    parsed_batches(parser, args)  # this checkout's reading of them, before any worktree
    if (problem := comparison_problem(parsed.revisions, parsed.rounds)) is not None:
        parser.error(problem)
    print(f"puma-eval {' '.join(args)} (MUJOCO_GL={os.environ.get('MUJOCO_GL', 'egl')})")
    times = compare(parsed.revisions, parsed.rounds, args)
    first = parsed.revisions[0]
    for rev, values in times.items():
        print(f"{rev:>12}: median {statistics.median(values):6.1f} s  ({', '.join(f'{v:.1f}' for v in values)})")
    for rev in parsed.revisions[1:]:
        ratios = [b / a for a, b in zip(times[first], times[rev], strict=True)]
        print(f"{rev} / {first}: median {statistics.median(ratios):.3f} ({min(ratios):.3f}-{max(ratios):.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
