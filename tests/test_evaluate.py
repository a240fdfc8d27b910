"""puma-eval: the scorecard files, --json, name errors, atomic writes, the metrics, the mismatch."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from puma_env.files import atomic_write, atomic_write_text
from train.evaluation import cli as evaluate
from train.evaluation import episodes
from train.evaluation import specs as controller_specs
from train.evaluation.scenarios import SCENARIO_NAMES, SCENARIOS, Scenario
from train.evaluation.scorecard import REQUIRED_KEYS, compute_metrics, episode_record, to_markdown

FIGURES = ("b1_joint_angles.png", "b2c_move.png", "c1_circle.png", "c4_beta.png", "c3_kp_sweep.png", "comparison.png")


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> tuple[Path, str]:
    """A tiny budget, run once for the module (the lab's figures asked for)."""
    out = tmp_path_factory.mktemp("eval") / "out"
    argv = [
        "--controllers",
        "osc",
        "spline_pd",
        "--scenarios",
        "circle",
        "--seeds",
        "0",
        "--figures",
        "--out",
        str(out),
    ]
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):  # in-process: the summary is what a fresh process prints
        code = evaluate.main([*argv, "--no-progress"])
    assert code == 0
    return out, stdout.getvalue()


def test_tiny_run_writes_a_complete_scorecard(tiny_run):
    out, stdout = tiny_run
    records = json.loads((out / "scorecard.json").read_text())
    assert isinstance(records, list) and len(records) == 2
    assert [(r["controller"], r["scenario"], r["seed"]) for r in records] == [
        ("osc", "circle", 0),
        ("spline_pd", "circle", 0),
    ]
    for r in records:
        assert set(REQUIRED_KEYS) <= set(r)
        assert r["steps"] == 500 and r["terminated"] is False  # C1: 5 s at 100 Hz
        assert r["duration_s"] == pytest.approx(5.0)  # the episode's last time, not its first step's
        assert all(math.isfinite(r[k]) for k in REQUIRED_KEYS[3:] if k != "terminated")
    with (out / "scorecard.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and set(REQUIRED_KEYS) <= set(rows[0])
    assert float(rows[0]["rms_position_error_mm"]) == pytest.approx(records[0]["rms_position_error_mm"])
    markdown = (out / "scorecard.md").read_text()
    assert markdown.startswith("| controller | scenario |") and "| osc | circle | 1 |" in markdown
    table = [line.replace("\\|", "") for line in markdown.splitlines() if line.startswith("|")]
    assert len(table) == 4 and len({line.count("|") for line in table}) == 1  # header, rule, 2 rows: same cells
    summary = stdout.splitlines()
    assert summary[0].split()[:3] == ["#", "controller", "mean"] and max(len(line) for line in summary) <= 100
    assert [line.split()[1] for line in summary[2:4]] == sorted(
        ("osc", "spline_pd"), key=lambda n: {r["controller"]: r["rms_position_error_mm"] for r in records}[n]
    )  # fmt: skip  (best first)
    assert f"full scorecard: {out / 'scorecard.md'}" in stdout
    for name in FIGURES:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    assert not [p.name for p in out.iterdir() if p.name.startswith(".") or p.suffix == ".tmp"]


def test_json_stdout_is_only_json(tmp_path, capsys):
    out = tmp_path / "json"
    code = evaluate.main(
        ["--controllers", "osc", "--scenarios", "circle", "--json", "--no-figures", "--no-progress", "--out", str(out)]
    )
    captured = capsys.readouterr()
    assert code == 0
    records = json.loads(captured.out)
    assert [r["controller"] for r in records] == ["osc"] and set(REQUIRED_KEYS) <= set(records[0])
    assert str(out) in captured.err
    assert json.loads((out / "scorecard.json").read_text()) == records


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--controllers", "osc,pid"],
            "unknown controller(s) pid; valid: osc, osc_friction, osc_observer, jacobian_transpose, spline_pd",
        ),
        (["--scenarios", "moon"], f"unknown scenario(s) moon; valid: {', '.join(SCENARIO_NAMES)}, all"),
        (["--video", "x.avi"], "the file must end in .gif or .mp4"),
        (["--video", ".gif"], "--video .gif: the file needs a name before .gif, e.g. video.gif"),
        (["--seeds", "0", "-2"], "--seeds must each be a whole number >= 0, got [0, -2]"),
        (["--n-seeds", "0"], "--n-seeds must be a whole number >= 1, got 0"),
    ],
)
def test_bad_names_exit_2_with_one_line(argv, message, capsys, tmp_path):
    assert evaluate.main([*argv, "--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and err.startswith("puma-eval: error:")
    assert not (tmp_path / "never").exists()  # nothing is run or written


def test_help_lists_the_names(capsys):
    with pytest.raises(SystemExit) as exit_info:
        evaluate.main(["--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    for name in (*controller_specs.BASELINES, *SCENARIO_NAMES, "--controllers", "--video", "--json", "--policy"):
        assert name in text


def test_atomic_write_replaces_and_leaves_no_temp_file(tmp_path, monkeypatch):
    target = tmp_path / "scorecard.json"
    atomic_write_text(target, "old")

    def fail(*args):
        raise OSError("disk full")

    monkeypatch.setattr("os.replace", fail)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_text(target, "new")
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["scorecard.json"]
    monkeypatch.undo()
    atomic_write_text(target, "new")
    assert target.read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["scorecard.json"]


def test_atomic_write_interrupted_by_ctrl_c_leaves_no_temp_file_and_the_target_as_it_was(tmp_path):
    target = tmp_path / "scorecard.json"
    atomic_write_text(target, "old")

    def interrupted(tmp: Path) -> None:
        tmp.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, interrupted)
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["scorecard.json"]


def test_metrics_equal_a_hand_computation():
    e = np.array([0.003, 0.002, 0.002])  # m: the largest at the first step, which counts
    a = np.array([0.0, 0.003, 0.004])  # rad
    tau = np.array([[1.0, -2.0, 0.5], [3.0, -2.0, 0.0], [0.0, 1.0, 0.5]])
    sat = np.array([[False, False, False], [True, False, True], [False, False, False]])
    r = np.array([0.5, 0.25, 1.0])
    m = compute_metrics(e, a, tau, sat, r)
    assert m["rms_position_error_mm"] == pytest.approx(math.sqrt((9 + 4 + 4) / 3))
    assert m["max_position_error_mm"] == pytest.approx(3.0)
    assert m["rms_orientation_error_mrad"] == pytest.approx(math.sqrt((0 + 9 + 16) / 3))
    assert m["saturated_fraction"] == pytest.approx(1 / 3)
    assert m["rms_torque_nm"] == pytest.approx(math.sqrt((1 + 4 + 0.25 + 9 + 4 + 0 + 0 + 1 + 0.25) / 9))
    assert m["rms_torque_j2_nm"] == pytest.approx(math.sqrt((4 + 4 + 1) / 3))
    # |Δτ|: step 1->2: 2 + 0 + 0.5, step 2->3: 3 + 3 + 0.5
    assert m["torque_variation_nm"] == pytest.approx(9.0)
    assert m["return"] == pytest.approx(1.75)
    with pytest.raises(ValueError, match="at least one step"):
        compute_metrics(e[:0], a[:0], tau[:0], sat[:0], r[:0])


def test_markdown_means_over_seeds():
    base = {k: 0.0 for k in REQUIRED_KEYS[3:]}
    records = [
        {**base, "controller": "osc", "scenario": "nominal", "seed": s, "rms_position_error_mm": v, "terminated": t}
        for s, v, t in ((0, 1.0, False), (1, 2.0, True))
    ]
    line = to_markdown(records).splitlines()[2]
    assert line.startswith("| osc | nominal | 2 | 1.500 |") and line.endswith("| 1/2 | – |")


def test_path_set_row_is_the_mean_and_the_worst_path():
    from train.evaluation.scorecard import path_set_record

    base = {k: 0.0 for k in REQUIRED_KEYS[3:]}
    paths = [
        {**base, "controller": "osc", "scenario": "unseen_paths", "seed": 0, "rms_position_error_mm": v,
         "max_position_error_mm": m, "terminated": t, "termination_reason": "position_error" if t else None}
        for v, m, t in ((1.0, 2.0, False), (4.0, 5.0, True), (1.0, 7.0, True))
    ]  # fmt: skip
    paths[2]["termination_reason"] = "unstable"
    record = path_set_record(paths)
    assert record["rms_position_error_mm"] == 2.0 and record["worst_rms_position_error_mm"] == 4.0
    assert record["worst_max_position_error_mm"] == 5.0  # the worst path's; the largest is another's
    assert record["largest_max_position_error_mm"] == 7.0 and record["largest_max_path"] == 2
    assert record["worst_path"] == 1 and record["paths"] == 3
    assert record["terminated"] and record["terminated_paths"] == 2
    assert record["termination_reason"] == "position_error"  # the first path that ended
    line = to_markdown([record]).splitlines()[2]
    # terminated: 2 of its 3 paths' episodes, as the summary counts them (it read 1/1, one seed)
    assert line.startswith("| osc | unseen_paths | 1 | 2.000 |") and line.endswith("| 2/3 | 4.000 |")


def test_scenarios_are_frozen_env_configs():
    assert set(SCENARIO_NAMES) >= {"nominal", "circle", "payload", "friction", "torque_noise", "line", "square", "word"}
    nominal = SCENARIOS["nominal"]
    assert isinstance(nominal, Scenario) and nominal.make_kwargs() == {"trajectory": "blended_circles"}
    with pytest.raises(TypeError):
        nominal.env_kwargs["payload"] = 2.0  # type: ignore[index]
    assert SCENARIOS["payload"].make_kwargs()["payload"] == 1.0
    assert SCENARIOS["friction"].make_kwargs()["friction_scale"] == 1.5


def test_residual_policy_config_is_merged_under_the_scenario(tmp_path):
    folder = tmp_path / "sac_residual"
    folder.mkdir()
    (folder / "model.zip").write_bytes(b"not read here")
    (folder / "config.yaml").write_text(
        "env:\n  action_mode: residual\n  residual_controller: osc\n  residual_scale: 0.2\n  payload_range: [0, 2]\n"
    )
    spec = controller_specs.policy_spec(folder / "model.zip")
    assert spec.name == "sac_residual" and spec.kind == "learned" and spec.action_mode == "residual"
    kwargs = episodes.env_kwargs(spec, SCENARIOS["payload"])
    assert kwargs["payload"] == 1.0 and kwargs["residual_scale"] == 0.2 and "payload_range" not in kwargs
    assert type(kwargs["residual_controller"]).__name__ == "OperationalSpaceController"
    assert [s.name for s in controller_specs.discover_policies(tmp_path)[0]] == ["sac_residual"]
    assert controller_specs.discover_policies(tmp_path / "absent") == ([], [])
    broken = tmp_path / "sac_broken"
    broken.mkdir()
    (broken / "model.zip").write_bytes(b"")
    (broken / "config.yaml").write_text("env:\n  action_mode: sideways\n")
    specs, notes = controller_specs.discover_policies(tmp_path)
    assert [s.name for s in specs] == ["sac_residual"] and "skipping policy sac_broken" in notes[0]


def test_payload_is_a_real_mismatch_for_osc():
    """+1 kg at the tip, unknown to the controller, worsens OSC on the first 2 s of C4."""
    short = {"trajectory": {"type": "blended_circle", "turns": 0.25}}
    nominal = Scenario("short", "a quarter turn of C4", short)
    loaded = Scenario("short_payload", "the same with +1 kg", {**short, "payload": 1.0})
    spec = controller_specs.ControllerSpec("osc")
    rms = [episode_record(episodes.run_episode(spec, s, 0))["rms_position_error_mm"] for s in (nominal, loaded)]
    assert rms[1] > 1.2 * rms[0]


def test_a_sac_model_runs_in_its_action_mode(tmp_path, capsys):
    """--policy PATH: a (tiny, untrained) residual policy is run with OSC underneath, scored like the rest."""
    sb3 = pytest.importorskip("stable_baselines3")
    import gymnasium as gym

    from controllers import make_controller

    folder = tmp_path / "sac_tiny"
    folder.mkdir()
    env = gym.make("PumaTrack-v0", action_mode="residual", residual_controller=make_controller("osc"))
    sb3.SAC("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, device="cpu", seed=0).save(folder / "model.zip")
    (folder / "config.yaml").write_text(
        "env:\n  action_mode: residual\n  residual_controller: osc\n  residual_scale: 0.05\n"
    )
    argv = ["--controllers", "osc", "--policy", str(folder / "model.zip"), "--scenarios", "circle", "--json"]
    assert evaluate.main([*argv, "--no-figures", "--no-progress", "--out", str(tmp_path / "out")]) == 0
    records = {r["controller"]: r for r in json.loads(capsys.readouterr().out)}
    assert set(records) == {"osc", "sac_tiny"}
    sac = records["sac_tiny"]
    assert sac["scenario"] == "circle" and sac["steps"] == 500 and not sac["terminated"]
    # OSC does the work, the residual is at most 5 % of the limits: the error stays that of OSC's order
    assert sac["rms_position_error_mm"] < 10 * records["osc"]["rms_position_error_mm"]


def test_video_without_display_is_a_usage_error(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    argv = ["--controllers", "osc", "--scenarios", "circle", "--video", str(tmp_path / "v.gif")]
    assert evaluate.main([*argv, "--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err
    assert "has no OpenGL backend" in err and "set MUJOCO_GL=egl (or osmesa)" in err and err.count("\n") == 1
    assert not (tmp_path / "never").exists()


def test_every_controller_keeps_the_same_path_of_a_path_set_for_the_comparison(tmp_path):
    # Before: each kept its worst path's log, so the comparison figure overlaid different paths.
    import yaml

    from train.evaluation.batches import evaluate
    from train.path_sets import TEST_SET, load_path_set

    test_set = load_path_set(TEST_SET)
    paths = tmp_path / "two.yaml"
    paths.write_text(yaml.safe_dump({"paths": [test_set[8], test_set[18]]}))
    scenario = Scenario("two", "two test-set paths", {}, path_set=paths)
    names = ("computed_torque", "osc")
    records, logs = evaluate([controller_specs.ControllerSpec(n) for n in names], [scenario], [0], False)
    assert [r["worst_path"] for r in records] == [0, 1]  # each controller's worst is another path
    first, second = (logs[(name, "two", 0)] for name in names)
    np.testing.assert_array_equal(first.x_desired, second.x_desired)  # both on the set's first path
    np.testing.assert_allclose(first.x_desired[0, :2], test_set[8]["points"][0], atol=1e-3)  # (not the circle)
