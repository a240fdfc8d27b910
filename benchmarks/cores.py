"""``python -m benchmarks.cores [--work N] [--rounds R] [--processes P]``: how much more work the
machine's cores do at once than one process alone.

One block is a fixed pure-Python loop (the kind of work most of the test suite and ``puma-eval``'s
controllers do). Each round times one block alone, then P blocks at once in P forked processes
(P = the usable cores by default); the figure is the median over rounds of
P x (seconds alone) / (seconds of the slowest of the P at once): P on a machine whose cores share
nothing, less where they share a physical core, a cache or a host. Rounds alternate the two so that
a load change hits both alike. The test suite's wall time is at least its CPU seconds
(``tests/cpu_report.py``) over this figure.
"""

from __future__ import annotations

import json
import multiprocessing
import statistics
import time

from puma_env.batch import machine_cores
from puma_env.validation import check_whole
from train.help_format import command_parser


def block(work: int) -> float:
    """Seconds of ``work`` iterations of a pure-Python sum."""
    start = time.perf_counter()
    total = 0
    for i in range(work):
        total += i
    return time.perf_counter() - start


def measure(work: int, rounds: int, processes: int) -> dict[str, object]:
    """Per round the seconds alone and at once; the median speed-up of P at once over one."""
    for name, value, minimum in (("work", work, 1), ("rounds", rounds, 1), ("processes", processes, 1)):
        check_whole(name, value, minimum)
    context = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn")
    alone, together = [], []
    with context.Pool(processes) as pool:
        pool.map(block, [work // 10] * processes)  # the workers start before the first timed round
        for _ in range(rounds):
            alone.append(pool.apply(block, (work,)))
            together.append(max(pool.map(block, [work] * processes, chunksize=1)))
    speedups = [processes * a / t for a, t in zip(alone, together, strict=True)]
    return {
        "processes": processes,
        "work": work,
        "alone_s": alone,
        "together_s": together,
        "speedup": statistics.median(speedups),
        "speedup_range": [min(speedups), max(speedups)],
    }


def main(argv: list[str] | None = None) -> None:
    parser = command_parser("python -m benchmarks.cores", __doc__)
    parser.add_argument("--work", type=int, default=20_000_000, help="loop iterations per block (default 20M)")
    parser.add_argument("--rounds", type=int, default=7, help="alternating rounds (default 7)")
    parser.add_argument("--processes", type=int, default=machine_cores(), help="blocks at once (default: the cores)")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON line")
    args = parser.parse_args(argv)
    try:
        result = measure(args.work, args.rounds, args.processes)
    except ValueError as error:
        parser.error(str(error))
    if args.json:
        print(json.dumps(result))
        return
    low, high = result["speedup_range"]  # type: ignore[misc]
    processes = f"{args.processes} process" + ("es" if args.processes > 1 else "")
    print(
        f"{processes} at once do {result['speedup']:.2f}x the work of one "
        f"(median of {args.rounds} rounds, range {low:.2f}-{high:.2f}; "
        f"one block alone {statistics.median(result['alone_s']):.2f} s)"  # type: ignore[arg-type]
    )


if __name__ == "__main__":
    main()
