"""Every seed of the shipped learned policies against the targets.

    python -m train.studies.seed_report [POLICY_DIR ...] [--out DIR]
    python -m train.studies.seed_report [POLICY_DIR ...] --curves docs/sac_seeds.png

A policy folder (default: the shipped policies of ``REPORTED_POLICIES``, those with targets here;
the policy trained for a tracker has its own report, ``train.studies.tracker_report``) keeps each training seed
in ``seeds/seed_<S>/`` (``model.zip``, ``config.yaml``, ``eval.csv``, ``learning_curve.png``). Each
seed and OSC run on ``nominal`` (C4), ``payload`` (+1 kg), ``friction`` (x 1.5), ``circle`` (C1,
for its largest error: the velocity jump at the start) and ``unseen_paths`` (the test set), seed 0,
as ``puma-eval`` runs them; the table gives each seed, the mean ± std and the median over seeds,
next to OSC (and a residual policy's base controller, when that is not the plain OSC) and the
targets of the policy's kind (``target_set``: SAC's torque and residual targets, PPO's). Σ|Δτ| is
a ratio to OSC's on the same scenario (on the test set: the ratio of the means over its paths).
``terminated`` counts the episodes that ended early over the five scenarios (the test set counts one
per path). ``--out`` also writes the records as JSON, the tables as ``seed_report.md`` and the
policies side by side (medians over seeds, minutes per seed) as ``learned.md``.
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from puma_env.files import atomic_write_text, file_path_problem, folder_path_problem
from train.evaluation.batches import evaluate
from train.evaluation.scenarios import get_scenarios
from train.evaluation.scorecard import to_json
from train.evaluation.specs import POLICIES_DIR, ControllerSpec, policy_spec
from train.help_format import command_parser

if TYPE_CHECKING:
    from matplotlib.figure import Figure

SCENARIOS = ("nominal", "payload", "friction", "circle", "unseen_paths")
REPORTED_POLICIES = ("sac_torque", "sac_residual", "ppo_torque")
TARGET_SETS = ("torque", "residual", "ppo torque", "ppo residual")
# column -> its target per target set (TARGET_SETS' order); "–": no target.
TARGETS: dict[str, tuple[str, str, str, str]] = {
    "C4 RMS [mm]": ("≤ 0.5", "≤ 0.03", "≤ 0.05", "–"),
    "test set mean RMS [mm]": ("≤ 1.0", "≤ 0.1", "≤ 0.08", "≤ 0.5 × base"),
    "test set worst RMS [mm]": ("–", "–", "–", "–"),
    "C4 orientation [mrad]": ("≤ 10", "≤ OSC's", "≤ 1", "≤ 1"),
    "test set orientation [mrad]": ("≤ 10", "≤ OSC's", "≤ 1", "≤ 1"),
    "C4 Σ|Δτ| / OSC": ("≤ 3", "≤ 3", "≤ 1", "≤ 1"),
    "test set Σ|Δτ| / OSC": ("≤ 3", "≤ 3", "–", "–"),
    "payload RMS [mm]": ("–", "≤ 0.02", "≤ 0.1", "≤ 0.5 × base"),
    "friction RMS [mm]": ("–", "–", "≤ 0.1", "–"),
    "C1 max [mm]": ("–", "–", "≤ 4", "–"),
    "terminated": ("0", "0", "0", "0"),
}


def target_set(spec: ControllerSpec) -> int:
    """The index in ``TARGET_SETS`` of a policy's targets: by its action mode, PPO's its own."""
    name = ("ppo " if spec.algorithm == "ppo" else "") + spec.action_mode
    return TARGET_SETS.index(name)


def seed_specs(folder: Path) -> list[ControllerSpec]:
    """One spec per ``seeds/seed_<S>/model.zip`` of a policy folder, named ``<policy>/seed_<S>``."""
    models = sorted((folder / "seeds").glob("seed_*/model.zip"), key=lambda p: int(p.parent.name.split("_")[1]))
    if not models:
        raise ValueError(f"{folder}: no seeds/seed_<S>/model.zip")
    return [policy_spec(m, f"{folder.name}/{m.parent.name}") for m in models]


def _by_scenario(records: Sequence[Mapping[str, Any]], name: str) -> dict[str, Mapping[str, Any]]:
    return {r["scenario"]: r for r in records if r["controller"] == name}


def columns(runs: Mapping[str, Mapping[str, Any]], osc: Mapping[str, Mapping[str, Any]]) -> dict[str, float]:
    """The table's values for one controller from its records per scenario."""
    nominal, payload, paths = runs["nominal"], runs["payload"], runs["unseen_paths"]
    friction, circle = runs["friction"], runs["circle"]
    single = (nominal, payload, friction, circle)
    terminated = sum(bool(r["terminated"]) for r in single) + int(paths["terminated_paths"])
    return {
        "C4 RMS [mm]": nominal["rms_position_error_mm"],
        "test set mean RMS [mm]": paths["rms_position_error_mm"],
        "test set worst RMS [mm]": paths["worst_rms_position_error_mm"],
        "C4 orientation [mrad]": nominal["rms_orientation_error_mrad"],
        "test set orientation [mrad]": paths["rms_orientation_error_mrad"],
        "C4 Σ|Δτ| / OSC": nominal["torque_variation_nm"] / osc["nominal"]["torque_variation_nm"],
        "test set Σ|Δτ| / OSC": paths["torque_variation_nm"] / osc["unseen_paths"]["torque_variation_nm"],
        "payload RMS [mm]": payload["rms_position_error_mm"],
        "friction RMS [mm]": friction["rms_position_error_mm"],
        "C1 max [mm]": circle["max_position_error_mm"],
        "terminated": float(terminated),
    }


def _cell(value: float, key: str) -> str:
    if key == "terminated":
        return f"{value:.0f}"
    return f"{value:.3f}" if abs(value) < 10 else f"{value:.1f}"


def residual_base(specs: Sequence[ControllerSpec]) -> str | None:
    """The base controller of residual policies, when it is not the plain OSC (one per folder)."""
    bases = {s.env_overrides.get("residual_controller", "osc") for s in specs if s.action_mode == "residual"}
    if len(bases) > 1:
        raise ValueError(f"the seeds of one policy have different residual bases: {sorted(bases)}")
    base = next(iter(bases), None)
    return None if base in (None, "osc") else base


def report(folder: Path, records: Sequence[Mapping[str, Any]], specs: Sequence[ControllerSpec]) -> str:
    osc = _by_scenario(records, "osc")
    per_seed = {s.name: columns(_by_scenario(records, s.name), osc) for s in specs}
    targets = target_set(specs[0])
    keys = list(TARGETS)
    head = "| " + " | ".join(["", *(k.replace("|", "\\|") for k in keys)]) + " |"
    lines = [f"### {folder.name}", "", head, "|---|" + "---:|" * len(keys)]
    lines.append("| target | " + " | ".join(TARGETS[k][targets] for k in keys) + " |")
    for name, values in per_seed.items():
        lines.append(f"| {name.split('/')[-1]} | " + " | ".join(_cell(values[k], k) for k in keys) + " |")
    for label, stat in (("mean ± std", None), ("median", statistics.median)):
        cells = []
        for k in keys:
            column = [v[k] for v in per_seed.values()]
            if stat is None:
                std = statistics.stdev(column) if len(column) > 1 else 0.0
                cells.append(f"{_cell(statistics.fmean(column), k)} ± {_cell(std, k)}")
            else:
                cells.append(_cell(stat(column), k))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    osc_values = columns(osc, osc)
    lines.append("| OSC | " + " | ".join(_cell(osc_values[k], k) for k in keys) + " |")
    base = residual_base(specs)
    if base is not None:
        base_values = columns(_by_scenario(records, base), osc)
        lines.append(f"| {base} (the base alone) | " + " | ".join(_cell(base_values[k], k) for k in keys) + " |")
    return "\n".join(lines) + "\n"


# The side-by-side table of the policies (``learned.md``): (header, column of ``TARGETS``).
SIDE_BY_SIDE: tuple[tuple[str, str], ...] = (
    ("C4 RMS [mm]", "C4 RMS [mm]"),
    ("payload [mm]", "payload RMS [mm]"),
    ("friction [mm]", "friction RMS [mm]"),
    ("test set mean [mm]", "test set mean RMS [mm]"),
    ("C1 max [mm]", "C1 max [mm]"),
    ("C4 Σ\\|Δτ\\| / OSC", "C4 Σ|Δτ| / OSC"),
)


def training_minutes(folder: Path) -> list[float]:
    """Each seed's training wall time to its last evaluation [min] (``eval.csv``'s ``wall_s``, the
    parts of a resumed run added: ``train.training.artifacts.run_seconds``)."""
    from train.training.artifacts import read_eval_rows, run_seconds

    rows = [read_eval_rows(p) for p in sorted((folder / "seeds").glob("seed_*/eval.csv"))]
    return [run_seconds(r)[-1] / 60.0 for r in rows if r]


def side_by_side(folders: Sequence[Path], records: Sequence[Mapping[str, Any]]) -> str:
    """One row per policy folder: the median over its seeds of the main columns, and the median
    minutes a seed trained (to its last evaluation; two trainings at a time on the 2-core machine)."""
    osc = _by_scenario(records, "osc")
    head = ["policy", "algorithm", *(h for h, _ in SIDE_BY_SIDE), "minutes per seed"]
    lines = ["| " + " | ".join(head) + " |", "|---|---|" + "---:|" * (len(head) - 2)]
    for folder in folders:
        specs = seed_specs(folder)
        per_seed = [columns(_by_scenario(records, s.name), osc) for s in specs]
        cells = [_cell(statistics.median(v[key] for v in per_seed), key) for _, key in SIDE_BY_SIDE]
        minutes = training_minutes(folder)
        wall = f"{statistics.median(minutes):.1f}" if minutes else "–"
        lines.append(f"| `{folder.name}` | {specs[0].algorithm.upper()} | " + " | ".join(cells) + f" | {wall} |")
    return "\n".join(lines) + "\n"


def seed_curves_figure(folders: Sequence[Path]) -> Figure:
    """Every seed's validation position and orientation RMS against env steps, one column per policy,
    one legend above them all (inside a panel it hid the ends of some policies' curves)."""
    from matplotlib.figure import Figure

    from train.training.artifacts import read_eval_rows

    fig = Figure(figsize=(5.0 * len(folders), 5.5), layout="constrained")
    axes = fig.subplots(2, len(folders), sharex="col", squeeze=False)
    seeds = sorted({p.parent.name for folder in folders for p in (folder / "seeds").glob("seed_*/eval.csv")})
    colors = {seed: f"C{k % 10}" for k, seed in enumerate(seeds)}  # a seed's colour in every panel
    for column, folder in enumerate(folders):
        top, bottom = axes[0][column], axes[1][column]
        for csv_path in sorted((folder / "seeds").glob("seed_*/eval.csv")):
            rows, seed = read_eval_rows(csv_path), csv_path.parent.name
            steps = [r.timesteps for r in rows]
            top.plot(steps, [r.tracking_rms_mm for r in rows], "o-", ms=3, color=colors[seed], label=seed)
            bottom.plot(steps, [r.orientation_rms_mrad for r in rows], "o-", ms=3, color=colors[seed])
        top.set_title(f"{folder.name}\nvalidation paths (deterministic policy)")
        top.set_ylabel("position RMS [mm]")
        bottom.set_ylabel("orientation RMS [mrad]")
        bottom.set_xlabel("env steps")
        for ax in (top, bottom):
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
    handles = {label: handle for ax in axes[0] for handle, label in zip(*ax.get_legend_handles_labels(), strict=True)}
    fig.legend(list(handles.values()), list(handles), loc="outside upper center", ncols=max(1, len(handles)))
    return fig


def plot_seed_curves(folders: Sequence[Path], path: Path) -> Path:
    """``seed_curves_figure(folders)`` written to the PNG ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    from puma_env.files import atomic_write

    fig = seed_curves_figure(folders)
    return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=90, format="png"))


def add_policy_folders(parser: argparse.ArgumentParser, shipped: Sequence[str]) -> None:
    """The ``policies`` argument of a report over seeds: folders, by default the ``shipped`` ones."""
    parser.add_argument(
        "policies",
        nargs="*",
        type=Path,
        default=[POLICIES_DIR / n for n in shipped],
        help=f"policy folders with seeds/seed_<S>/ (default: the shipped {', '.join(shipped)})",
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.studies.seed_report", __doc__)
    add_policy_folders(parser, REPORTED_POLICIES)
    parser.add_argument("--out", type=Path, help="folder for seed_report.json, seed_report.md and learned.md")
    parser.add_argument("--curves", type=Path, help="also draw every seed's learning curves to this PNG, and stop")
    args = parser.parse_args(argv)
    if args.curves is not None:
        problem = file_path_problem("--curves", args.curves)
    else:
        problem = folder_path_problem("--out", args.out) if args.out is not None else None
    if problem:
        parser.error(problem)
    if args.curves is not None:
        bare = [f for f in args.policies if not any((f / "seeds").glob("seed_*/eval.csv"))]
        if bare:
            parser.error(f"{', '.join(map(str, bare))}: no seeds/seed_<S>/eval.csv to draw")
        print(f"wrote {plot_seed_curves(args.policies, args.curves)}")
        return 0
    try:  # every folder's seeds before any evaluation
        seeds = {folder: seed_specs(folder) for folder in args.policies}
    except ValueError as error:
        parser.error(str(error))
    scenarios = get_scenarios(SCENARIOS)
    texts, all_records = [], []
    for folder, specs in seeds.items():
        base = residual_base(specs)
        baselines = [ControllerSpec("osc")] + ([ControllerSpec(base)] if base is not None else [])
        records, _ = evaluate([*baselines, *specs], scenarios, [0], progress=False)
        all_records += records
        texts.append(report(folder, records, specs))
        print(texts[-1], flush=True)
    if args.out is not None:
        atomic_write_text(args.out / "seed_report.json", to_json(all_records))
        atomic_write_text(args.out / "seed_report.md", "\n".join(texts))
        atomic_write_text(args.out / "learned.md", side_by_side(args.policies, all_records))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
