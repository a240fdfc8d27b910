"""Where a ``puma-eval`` run's time goes: each batch it plays, played alone in one process.

    python -m benchmarks.eval_batches [--args="ARGS"]    (puma-eval's arguments; default: --no-figures)

The batches are those ``puma-eval ARGS`` plays (its controllers, ``--policy`` models, scenarios,
plant options and seeds, read as it reads them). Prints per batch its controllers, its episodes,
its policy's load (the first load includes torch's import) and its play [s], one batch after the
other; then the two processes' shares as ``train.evaluation.batches.play_jobs`` splits the batches
on two cores (``process_split``: this process the analytic, MPC and user controllers, the forked
worker the learned policies, loaded there). Each share is its work alone: side by side, two
processes on two cores each run slower than alone (``python -m benchmarks.cores``).
"""

from __future__ import annotations

import shlex
import sys
import time
from collections.abc import Sequence

from benchmarks.evaluation import add_args_option, parsed_batches
from train.help_format import command_parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m benchmarks.eval_batches", __doc__)
    add_args_option(parser)
    args = shlex.split(parser.parse_args(argv).args)
    from train.evaluation.batches import load_policies, one_torch_thread, process_split
    from train.evaluation.episodes import play

    batches = parsed_batches(parser, args)
    here, _ = process_split([group for group, _ in batches])
    shares = {"here": 0.0, "worker": 0.0}
    print(f"{'episodes':>8} {'load [s]':>9} {'play [s]':>9}  batch of")
    for k, (group, runs) in enumerate(batches):
        start = time.perf_counter()
        with one_torch_thread(group[0].kind == "learned"):  # as puma-eval plays a learned batch
            model = load_policies(group[:1]).get(group[0].name)
            loaded = time.perf_counter()
            play(group, runs, model)
            played = time.perf_counter()
        shares["here" if k in here else "worker"] += played - start
        names = ", ".join(spec.name for spec in group)
        print(f"{len(runs) * len(group):>8} {loaded - start:>9.2f} {played - loaded:>9.2f}  {names}", flush=True)
    print(f"this process's batches: {shares['here']:.1f} s; the worker's (loads included): {shares['worker']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
