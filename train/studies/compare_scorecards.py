"""Two puma-eval scorecards, row by row: ``python -m train.studies.compare_scorecards OLD NEW``.

Both are ``scorecard.json`` files (``puma-eval --out DIR`` writes one; ``--json`` prints one). Rows
are matched by (controller, scenario, seed); every value but ``wall_s`` is compared, numbers to
``--digits`` significant digits (3 by default). It prints how many values agree bit for bit, how
many to those digits, and each one that does not, and exits 1 when a value or a row differs.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from puma_env.validation import whole_rule
from train.evaluation.scorecard import read_scorecard
from train.help_format import command_parser

Key = tuple[str, str, int]


def rows(path: Path) -> dict[Key, dict[str, Any]]:
    return {(r["controller"], r["scenario"], int(r["seed"])): r for r in read_scorecard(path)}


def same_to(a: Any, b: Any, digits: int) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return float(f"{a:.{digits}g}") == float(f"{b:.{digits}g}")
    return a == b


def compare(
    old: dict[Key, dict[str, Any]], new: dict[Key, dict[str, Any]], digits: int
) -> tuple[int, int, int, list[str]]:
    """(values compared, equal bit for bit, equal to ``digits``, the differences as lines)."""
    total = exact = close = 0
    differences = [f"only in OLD: {key}" for key in old if key not in new]
    differences += [f"only in NEW: {key}" for key in new if key not in old]
    for key in old.keys() & new.keys():
        for name in sorted(old[key].keys() | new[key].keys()):
            if name == "wall_s":
                continue
            a, b = old[key].get(name), new[key].get(name)
            total += 1
            exact += a == b
            if same_to(a, b, digits):
                close += 1
            else:
                differences.append(f"{key} {name}: {a!r} -> {b!r}")
    return total, exact, close, differences


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.studies.compare_scorecards", __doc__)
    parser.add_argument("old", type=Path, help="the earlier scorecard.json")
    parser.add_argument("new", type=Path, help="the later scorecard.json")
    parser.add_argument("--digits", type=int, default=3, help="significant digits a number must agree to")
    args = parser.parse_args(argv)
    if args.digits < 1:
        parser.error(f"--digits must be {whole_rule(1)}, got {args.digits}")
    try:
        old, new = rows(args.old), rows(args.new)
    except (OSError, ValueError) as error:
        print(f"compare_scorecards: error: {error}", file=sys.stderr)
        return 2
    total, exact, close, differences = compare(old, new, args.digits)
    print(f"{len(old.keys() & new.keys())} rows in both; {total} values (wall_s left out)")
    print(f"equal bit for bit: {exact}; equal to {args.digits} significant digits: {close}")
    for line in differences:
        print(f"  {line}")
    return 1 if differences else 0


if __name__ == "__main__":
    sys.exit(main())
