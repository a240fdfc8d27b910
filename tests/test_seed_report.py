"""The per-seed report of the learned policies: each seed, mean ± std, median, OSC, targets."""

from __future__ import annotations

from pathlib import Path

from train.evaluation.specs import ControllerSpec
from train.studies.seed_report import columns, report


def _records(name: str, rms: float, variation: float, terminated_paths: int = 0) -> list[dict]:
    base = {"controller": name, "seed": 0, "rms_orientation_error_mrad": 2.0, "terminated": False}
    return [
        {**base, "scenario": "nominal", "rms_position_error_mm": rms, "torque_variation_nm": variation},
        {**base, "scenario": "payload", "rms_position_error_mm": 2 * rms, "torque_variation_nm": variation},
        {**base, "scenario": "friction", "rms_position_error_mm": 1.5 * rms, "torque_variation_nm": variation},
        {**base, "scenario": "circle", "rms_position_error_mm": rms, "max_position_error_mm": 7 * rms,
         "torque_variation_nm": variation},
        {**base, "scenario": "unseen_paths", "rms_position_error_mm": 3 * rms, "torque_variation_nm": variation / 2,
         "worst_rms_position_error_mm": 5 * rms, "terminated_paths": terminated_paths,
         "terminated": bool(terminated_paths)},
    ]  # fmt: skip


def test_columns_are_ratios_to_osc_and_count_terminated_paths():
    by = {r["scenario"]: r for r in _records("a", 1.0, 1800.0, terminated_paths=2)}
    osc = {r["scenario"]: r for r in _records("osc", 0.5, 900.0)}
    values = columns(by, osc)
    assert values["C4 RMS [mm]"] == 1.0 and values["test set mean RMS [mm]"] == 3.0
    assert values["test set worst RMS [mm]"] == 5.0 and values["payload RMS [mm]"] == 2.0
    assert values["C4 Σ|Δτ| / OSC"] == 2.0 and values["test set Σ|Δτ| / OSC"] == 2.0
    assert values["friction RMS [mm]"] == 1.5 and values["C1 max [mm]"] == 7.0
    assert values["terminated"] == 2.0


def test_report_has_every_seed_the_mean_std_median_and_osc():
    specs = [ControllerSpec(f"sac_torque/seed_{s}", "learned", Path("m.zip")) for s in (0, 1, 2)]
    records = _records("osc", 0.5, 900.0)
    for spec, rms in zip(specs, (1.0, 2.0, 6.0), strict=True):
        records += _records(spec.name, rms, 900.0)
    text = report(Path("sac_torque"), records, specs)
    lines = text.splitlines()
    assert lines[4].startswith("| target | ≤ 0.5 | ≤ 1.0 |")
    assert [line.split(" | ")[0] for line in lines[5:]] == ["| seed_0", "| seed_1", "| seed_2", "| mean ± std",
                                                            "| median", "| OSC"]  # fmt: skip
    assert lines[8].startswith("| mean ± std | 3.000 ± 2.646 |") and lines[9].startswith("| median | 2.000 |")


def test_ppo_policies_get_their_own_targets():
    specs = [ControllerSpec("ppo_torque/seed_0", "learned", Path("m.zip"), algorithm="ppo")]
    records = _records("osc", 0.5, 900.0) + _records(specs[0].name, 0.04, 800.0)
    lines = report(Path("ppo_torque"), records, specs).splitlines()
    assert lines[2].endswith("| payload RMS [mm] | friction RMS [mm] | C1 max [mm] | terminated |")
    assert lines[4].startswith("| target | ≤ 0.05 | ≤ 0.08 | – | ≤ 1 | ≤ 1 | ≤ 1 | – | ≤ 0.1 | ≤ 0.1 | ≤ 4 | 0 |")
    assert lines[5].startswith("| seed_0 | 0.040 | 0.120 |")


def test_a_residual_policy_on_another_base_gets_the_base_alone_as_a_row():
    overrides = {"action_mode": "residual", "residual_controller": "osc_friction"}
    specs = [ControllerSpec(f"sac_residual/seed_{s}", "learned", Path("m.zip"), overrides) for s in (0, 1, 2)]
    records = _records("osc", 0.5, 900.0) + _records("osc_friction", 0.04, 1300.0)
    for spec in specs:
        records += _records(spec.name, 0.1, 600.0)
    lines = report(Path("sac_residual"), records, specs).splitlines()
    assert lines[4].startswith("| target | ≤ 0.03 | ≤ 0.1 |")
    assert lines[-2].startswith("| OSC | 0.500 |")
    assert lines[-1].startswith("| osc_friction (the base alone) | 0.040 | 0.120 |")
    assert lines[-1].endswith("| 1.444 | 1.444 | 0.080 | 0.060 | 0.280 | 0 |")  # its Σ|Δτ| over OSC's
    plain = [ControllerSpec("sac_residual/seed_0", "learned", Path("m.zip"), {"action_mode": "residual"})]
    assert report(Path("sac_residual"), _records("osc", 0.5, 900.0) + _records(plain[0].name, 0.1, 600.0),
                  plain).splitlines()[-1].startswith("| OSC |")  # fmt: skip


def test_the_policies_side_by_side_are_medians_over_seeds_with_minutes_per_seed(tmp_path):
    from train.studies.seed_report import side_by_side
    from train.training.artifacts import EvalRow, append_eval_row

    folder = tmp_path / "ppo_torque"
    records = _records("osc", 0.5, 900.0)
    for seed, (rms, minutes) in enumerate(((0.04, 10.0), (0.06, 12.0), (0.2, 20.0))):  # median 12, mean 14
        run = folder / "seeds" / f"seed_{seed}"
        run.mkdir(parents=True)
        (run / "model.zip").write_bytes(b"")
        (run / "config.yaml").write_text("algorithm: ppo\nenv: {action_mode: torque}\n", encoding="utf-8")
        append_eval_row(run / "eval.csv", EvalRow(1000, 1.0, 100.0, rms, rms, 0.1, 1.0, 60.0 * minutes))
        records += _records(f"ppo_torque/seed_{seed}", rms, 450.0)
    lines = side_by_side([folder], records).splitlines()
    assert lines[0].startswith("| policy | algorithm | C4 RMS [mm] | payload [mm] |")
    assert lines[1].count("|") == lines[0].count("|") - lines[0].count("\\|")
    assert lines[2] == "| `ppo_torque` | PPO | 0.060 | 0.120 | 0.090 | 0.180 | 0.420 | 0.500 | 12.0 |"


def test_the_readmes_learned_table_is_the_seed_reports():
    root = Path(__file__).resolve().parents[1]
    text = (root / "README.md").read_text(encoding="utf-8")
    block = text.split("<!-- learned-table:")[1].split("-->", 1)[1].split("<!-- /learned-table -->")[0]
    assert block.strip() == (root / "docs" / "results" / "seeds" / "learned.md").read_text(encoding="utf-8").strip()


def test_the_tracker_report_has_every_seed_its_median_and_the_baselines():
    from train.studies.tracker_report import BASELINES, SCENARIOS
    from train.studies.tracker_report import report as tracker_report

    seeds = [f"ppo_torque_tracker/seed_{s}" for s in (0, 1, 2)]
    records = [
        {"controller": name, "scenario": scenario, "rms_position_error_mm": rms * (k + 1), "terminated": rms > 50}
        for name, rms in [*zip(seeds, (0.2, 0.4, 60.0), strict=True), *((b, 0.01) for b in BASELINES)]
        for k, scenario in enumerate(SCENARIOS)
    ]
    lines = tracker_report(records, {"ppo_torque_tracker": seeds}).splitlines()
    assert lines[0] == "| controller | `nominal` RMS [mm] | `pumasim` RMS [mm] | `pumasim_tracker` RMS [mm] |"
    assert lines[2] == "| `ppo_torque_tracker/seed_0` | 0.200 | 0.400 | 0.600 |"
    early = "(ended early)"
    assert lines[4] == f"| `ppo_torque_tracker/seed_2` | 60.0 {early} | 120.0 {early} | 180.0 {early} |"
    assert lines[5] == "| `ppo_torque_tracker`, median | 0.400 | 0.800 | 1.200 |"
    assert [line.split(" | ")[0] for line in lines[6:]] == [f"| `{b}`" for b in BASELINES]
    for record in records:  # a median above 10 mm as its seeds' cells show theirs, to 0.1 mm
        record["rms_position_error_mm"] *= 30.0
    assert (
        tracker_report(records, {"ppo_torque_tracker": seeds})
        .splitlines()[5]
        .startswith("| `ppo_torque_tracker`, median | 12.0 | 24.0 |")
    )


def test_columns_take_c4_orientation_from_nominal_and_count_a_circle_that_ended_early():
    by = {r["scenario"]: r for r in _records("a", 1.0, 900.0)}
    by["unseen_paths"] = {**by["unseen_paths"], "rms_orientation_error_mrad": 9.0}
    by["circle"] = {**by["circle"], "terminated": True}
    values = columns(by, {r["scenario"]: r for r in _records("osc", 0.5, 900.0)})
    assert values["C4 orientation [mrad]"] == 2.0 and values["test set orientation [mrad]"] == 9.0
    assert values["terminated"] == 1.0


def test_two_seeds_get_their_sample_std_and_cells_from_10_on_one_decimal():
    from train.studies.seed_report import _cell

    specs = [ControllerSpec(f"sac_torque/seed_{s}", "learned", Path("m.zip")) for s in (0, 1)]
    records = _records("osc", 0.5, 900.0) + _records(specs[0].name, 1.0, 900.0) + _records(specs[1].name, 3.0, 900.0)
    lines = report(Path("sac_torque"), records, specs).splitlines()
    assert lines[3].count("|") == lines[2].count("|") - lines[2].count("\\|")  # the separator: a cell a column
    assert lines[5].endswith(" | 0 |") and lines[7].startswith("| mean ± std | 2.000 ± 1.414 |")
    assert (_cell(9.9994, "C4 RMS [mm]"), _cell(10.0, "C4 RMS [mm]")) == ("9.999", "10.0")


def test_seeds_are_in_numeric_order(tmp_path):
    from train.studies.seed_report import seed_specs

    for seed in (10, 2):
        (tmp_path / "sac_torque" / "seeds" / f"seed_{seed}").mkdir(parents=True)
        (tmp_path / "sac_torque" / "seeds" / f"seed_{seed}" / "model.zip").write_bytes(b"")
    assert [s.name for s in seed_specs(tmp_path / "sac_torque")] == ["sac_torque/seed_2", "sac_torque/seed_10"]


def test_minutes_per_seed_are_the_median_and_a_resumed_seed_counts_both_parts(tmp_path):
    from train.studies.seed_report import training_minutes
    from train.training.artifacts import EvalRow, append_eval_row

    walls = {0: (600.0,), 1: (600.0, 300.0), 2: (3000.0,)}  # seed_1 resumed: 10 + 5 min
    for seed, wall in walls.items():
        for k, w in enumerate(wall, start=1):
            row = EvalRow(1000 * k, 1.0, 100.0, 1.0, 1.0, 1.0, 1.0, w)
            append_eval_row(tmp_path / "seeds" / f"seed_{seed}" / "eval.csv", row)
    assert training_minutes(tmp_path) == [10.0, 15.0, 50.0]


def test_the_learning_curves_legend_is_above_every_panel_and_a_seed_keeps_its_colour():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from train.evaluation.specs import POLICIES_DIR
    from train.studies.seed_report import REPORTED_POLICIES, seed_curves_figure

    fig = seed_curves_figure([POLICIES_DIR / name for name in REPORTED_POLICIES])
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.canvas.draw()
    assert all(ax.get_legend() is None for ax in fig.axes)
    (legend,) = fig.legends
    assert [text.get_text() for text in legend.get_texts()] == ["seed_0", "seed_1", "seed_2"]
    box = legend.get_window_extent(renderer)
    assert all(not box.overlaps(ax.get_tightbbox(renderer)) for ax in fig.axes), "the legend is on a panel"
    for ax in fig.axes[: len(REPORTED_POLICIES)]:  # the position panels: seed k in colour Ck
        assert [line.get_color() for line in ax.lines] == ["C0", "C1", "C2"]
