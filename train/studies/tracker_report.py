"""Every seed of the learned policies on the course simulator, with encoders and with a tracker.

    python -m train.studies.tracker_report [POLICY_DIR ...] [--out DIR]

Each seed of each policy folder (default: ``TRACKER_POLICIES``, the policy trained for a tracker
first) runs C4 on ``nominal`` (the default plant), ``pumasim`` (the course simulator, the robot
measuring its encoders) and ``pumasim_tracker`` (the same with an external tracker), seed 0, as
``puma-eval`` runs them, beside the observer OSC and OSC on the seed's model and on the identified
one (``@pumasim``). The table gives each seed's position RMS [mm] (with the episodes that ended
early), the median over seeds, and the analytic rows. ``--out`` writes ``tracker_report.md`` and
the records as ``tracker_report.json``.
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from puma_env.files import atomic_write_text, folder_path_problem
from train.evaluation.batches import evaluate
from train.evaluation.scenarios import get_scenarios
from train.evaluation.scorecard import to_json
from train.evaluation.specs import ControllerSpec
from train.help_format import command_parser
from train.studies.seed_report import add_policy_folders, seed_specs

SCENARIOS = ("nominal", "pumasim", "pumasim_tracker")
TRACKER_POLICIES = ("ppo_torque_tracker", "ppo_torque", "sac_torque")
BASELINES = ("osc_observer", "osc", "osc_observer@pumasim", "osc@pumasim")


def _rms(rms: float) -> str:
    """An RMS [mm] as every cell of the table shows it: three decimals below 10 mm, one above."""
    return f"{rms:.3f}" if rms < 10 else f"{rms:.1f}"


def _cell(record: Mapping[str, Any]) -> str:
    return _rms(record["rms_position_error_mm"]) + (" (ended early)" if record["terminated"] else "")


def report(records: Sequence[Mapping[str, Any]], seeds: Mapping[str, Sequence[str]]) -> str:
    """The markdown table: one row per seed (``seeds``: each policy's seed names, as the records
    name them), a median row per policy, then the baselines."""
    by = {(r["controller"], r["scenario"]): r for r in records}
    lines = [
        "| controller | " + " | ".join(f"`{s}` RMS [mm]" for s in SCENARIOS) + " |",
        "|---|" + "---:|" * len(SCENARIOS),
    ]
    for policy, names in seeds.items():
        for name in names:
            lines.append(f"| `{name}` | " + " | ".join(_cell(by[name, s]) for s in SCENARIOS) + " |")
        medians = [statistics.median(by[n, s]["rms_position_error_mm"] for n in names) for s in SCENARIOS]
        lines.append(f"| `{policy}`, median | " + " | ".join(_rms(m) for m in medians) + " |")
    for name in BASELINES:
        lines.append(f"| `{name}` | " + " | ".join(_cell(by[name, s]) for s in SCENARIOS) + " |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.studies.tracker_report", __doc__)
    add_policy_folders(parser, TRACKER_POLICIES)
    parser.add_argument("--out", type=Path, help="folder for tracker_report.md and tracker_report.json")
    args = parser.parse_args(argv)
    problem = folder_path_problem("--out", args.out) if args.out else None
    if problem:
        parser.error(problem)
    try:  # every folder's seeds before any evaluation
        seeds = {folder.name: seed_specs(folder) for folder in args.policies}
    except ValueError as error:
        parser.error(str(error))
    specs = [ControllerSpec(name) for name in BASELINES] + [spec for group in seeds.values() for spec in group]
    records, _ = evaluate(specs, get_scenarios(SCENARIOS), [0], progress=False)
    text = report(records, {policy: [spec.name for spec in group] for policy, group in seeds.items()})
    print(text, end="", flush=True)
    if args.out is not None:
        atomic_write_text(args.out / "tracker_report.json", to_json(records))
        atomic_write_text(args.out / "tracker_report.md", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
