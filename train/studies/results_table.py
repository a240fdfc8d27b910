"""The compact results table of the README, from a scorecard that puma-eval wrote.

    python -m train.studies.results_table docs/results/scorecard.json

Reads a ``scorecard.json`` that ``puma-eval`` wrote (``puma-eval --out DIR`` with the default
scenarios) and prints one Markdown row per controller, best C4 first:

| column | scorecard record | key |
|--------|------------------|-----|
| C4 RMS [mm] | scenario ``nominal`` | ``rms_position_error_mm`` |
| payload RMS [mm] | scenario ``payload`` (+1 kg at the tip) | ``rms_position_error_mm`` |
| unseen paths RMS [mm] | scenario ``unseen_paths`` (the mean over its paths) | ``rms_position_error_mm`` |
| C1 max [mm] | scenario ``circle`` | ``max_position_error_mm`` |
| Σ\\|Δτ\\| on C4 [Nm] | scenario ``nominal`` | ``torque_variation_nm`` |

A value is the mean over the run's seeds; a scenario the run did not play is a dash. Nothing is
run: the table is the file's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from train.evaluation.scorecard import read_scorecard
from train.help_format import command_parser

# (header, scenario, record key, format)
COLUMNS: tuple[tuple[str, str, str, str], ...] = (
    ("C4 RMS [mm]", "nominal", "rms_position_error_mm", ".3f"),
    ("payload RMS [mm]", "payload", "rms_position_error_mm", ".3f"),
    ("unseen paths RMS [mm]", "unseen_paths", "rms_position_error_mm", ".3f"),
    ("C1 max [mm]", "circle", "max_position_error_mm", ".2f"),
    ("Σ\\|Δτ\\| on C4 [Nm]", "nominal", "torque_variation_nm", ".0f"),
)


read_records = read_scorecard  # the scorecard's own reader


def mean_value(records: Sequence[Mapping[str, Any]], controller: str, scenario: str, key: str) -> float:
    """The mean over seeds of ``key`` in the records of ``controller`` on ``scenario`` (nan: none)."""
    values = [float(r[key]) for r in records if r["controller"] == controller and r["scenario"] == scenario]
    return sum(values) / len(values) if values else math.nan


def check_records(records: Sequence[Mapping[str, Any]], path: Path) -> None:
    """ValueError naming the first record of ``path`` that lacks a key the table reads: its
    scenario, or a column's key on a scenario the table shows."""
    for k, record in enumerate(records):
        keys = ["scenario", *(key for _, scenario, key, _ in COLUMNS if scenario == record.get("scenario"))]
        missing = [key for key in dict.fromkeys(keys) if key not in record]
        if missing:
            raise ValueError(f"{path}: record {k} (controller {record['controller']!r}) has no {missing[0]!r}")


def table(records: Sequence[Mapping[str, Any]]) -> str:
    """The Markdown table of the module doc, one row per controller, best C4 RMS first."""
    controllers = list(dict.fromkeys(r["controller"] for r in records))
    rows = {c: [mean_value(records, c, s, k) for _, s, k, _ in COLUMNS] for c in controllers}
    order = sorted(controllers, key=lambda c: (math.isnan(rows[c][0]), rows[c][0]))
    lines = ["| controller | " + " | ".join(h for h, *_ in COLUMNS) + " |", "|---|" + "---:|" * len(COLUMNS)]
    for c in order:
        cells = ["–" if math.isnan(v) else format(v, fmt) for v, (*_, fmt) in zip(rows[c], COLUMNS, strict=True)]
        lines.append(f"| `{c}` | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.studies.results_table", __doc__)
    parser.add_argument("scorecard", type=Path, help="a scorecard.json written by puma-eval")
    args = parser.parse_args(argv)
    try:
        records = read_records(args.scorecard)
        check_records(records, args.scorecard)
    except (OSError, ValueError) as error:
        parser.error(str(error))
    print(table(records), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
