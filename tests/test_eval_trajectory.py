"""puma-eval --trajectory (files and presets) with the plant options; infeasible paths refused."""

from __future__ import annotations

import json

import pytest
import yaml

from puma_env.trajectories import PRESET_NAMES, check_feasible, trajectory_from_config
from train.evaluation import cli as evaluate
from train.evaluation.episodes import run_episode
from train.evaluation.scenarios import Scenario
from train.evaluation.scorecard import episode_record
from train.evaluation.specs import ControllerSpec

TRIANGLE = {"type": "polygon", "sides": 3, "radius": 0.1, "center": [0.6, 0.3]}


def run_json(argv: list[str], tmp_path, capsys) -> list[dict]:
    code = evaluate.main([*argv, "--json", "--no-figures", "--no-progress", "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return json.loads(captured.out)


def test_a_trajectory_file_and_a_preset_on_a_changed_plant(tmp_path, capsys):
    path = tmp_path / "triangle.yaml"
    path.write_text(yaml.safe_dump(TRIANGLE))
    plant = ["--payload", "0.5", "--friction-scale", "1.2", "--torque-noise", "0.01"]
    argv = ["--controllers", "osc", "--trajectory", str(path), "--trajectory", "line", *plant]
    records = run_json(argv, tmp_path, capsys)
    label = "payload 0.5 kg, friction x1.2, torque noise 0.01"
    assert [r["scenario"] for r in records] == [f"{path} [{label}]", f"line [{label}]"]  # only these run
    # The row is the episode of the env made with that trajectory and plant, nothing else.
    kwargs = {"payload": 0.5, "friction_scale": 1.2, "torque_noise_scale": 0.01}
    for record, trajectory in zip(records, (TRIANGLE, "line"), strict=True):
        log = run_episode(ControllerSpec("osc"), Scenario("same", "", {"trajectory": trajectory, **kwargs}), 0)
        assert record["rms_position_error_mm"] == episode_record(log)["rms_position_error_mm"]
        assert record["steps"] == log.steps


def test_named_scenarios_and_trajectories_run_together(tmp_path, capsys):
    records = run_json(["--controllers", "osc", "--scenarios", "circle", "--trajectory", "line"], tmp_path, capsys)
    assert [r["scenario"] for r in records] == ["circle", "line"]


def test_an_infeasible_path_is_refused_with_check_feasibles_message(tmp_path, capsys):
    config = {"type": "circle", "radius": 0.5}
    path = tmp_path / "big.yaml"
    path.write_text(yaml.safe_dump(config))
    expected = "infeasible trajectory: " + "; ".join(check_feasible(trajectory_from_config(config, False)).problems)
    out = tmp_path / "never"
    assert evaluate.main(["--trajectory", "square", "--trajectory", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == f"puma-eval: error: --trajectory {path}: {expected}\n"
    assert not out.exists()  # nothing ran, nothing written


def test_a_path_infeasible_on_the_chosen_plant_is_refused(tmp_path, capsys):
    out = tmp_path / "never"
    assert evaluate.main(["--trajectory", "word", "--payload", "40", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("puma-eval: error: scenario 'word [payload 40 kg]': infeasible trajectory: torque of joint")
    assert not out.exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--trajectory", "moon"], f"--trajectory moon: neither a trajectory config file (.yaml) nor a preset "
         f"({', '.join(PRESET_NAMES)})"),
        (["--trajectory", "absent.yaml"], "--trajectory absent.yaml: cannot read it (No such file or directory)"),
        (["--trajectory", "EMPTY"], "the file is empty; expected a trajectory config mapping"),
        (["--trajectory", "word", "--scenarios", "word"], "scenario(s) word given twice"),
        (["--payload", "-1"], "--payload must be a finite number >= 0, got -1.0"),
        (["--friction-scale", "nan"], "--friction-scale must be a finite number >= 0, got nan"),
    ],
)  # fmt: skip
def test_bad_trajectory_arguments_exit_2(argv, message, tmp_path, capsys):
    (tmp_path / "empty.yaml").write_text("")
    argv = [str(tmp_path / "empty.yaml") if a == "EMPTY" else a for a in argv]
    assert evaluate.main([*argv, "--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "never").exists()


def test_the_row_name_the_docs_show_is_the_one_a_run_gives(monkeypatch):
    from pathlib import Path

    from train.evaluation.custom_scenarios import PlantOptions, compose

    root = Path(__file__).resolve().parents[1]
    monkeypatch.chdir(root)  # where the docs' command runs
    command = Path("docs/examples/eval_custom.sh").read_text().splitlines()[0].split()
    assert command[:3] == ["puma-eval", "--trajectory", "configs/trajectories/word.yaml"]
    payload = float(command[command.index("--payload") + 1])
    (row, *_) = compose([], [command[2]], PlantOptions(payload=payload))
    assert f"(`{row.name}`)" in " ".join(Path("docs/benchmark-your-controller.md").read_text().split())


def test_a_shipped_trajectory_file_is_found_from_any_folder(tmp_path, monkeypatch):
    from puma_env.resources import configs_dir
    from train.evaluation.custom_scenarios import PlantOptions, compose

    monkeypatch.chdir(tmp_path)  # an empty folder, as after pip install
    (row,) = compose([], ["configs/trajectories/word.yaml"], PlantOptions())
    shipped = yaml.safe_load((configs_dir() / "trajectories" / "word.yaml").read_text())
    assert row.name == "configs/trajectories/word.yaml" and row.env_kwargs["trajectory"] == shipped


def test_a_scenario_on_another_plant_is_played_by_the_controllers_of_its_base_scenario():
    # Before: "nominal [payload 0.5 kg]" matched no controller's only_scenarios, so the default run
    # with --payload left the MPC (and the tracker's policy) out.
    from train.evaluation.custom_scenarios import PlantOptions, with_plant
    from train.evaluation.scenarios import SCENARIOS
    from train.evaluation.selection import playing, select_controllers

    default, _ = select_controllers(None, [], [], has_sb3=False)
    heavier = with_plant(SCENARIOS["nominal"], PlantOptions(payload=0.5))
    assert heavier.name == "nominal [payload 0.5 kg]" and heavier.base_name == "nominal"
    assert "mpc" in [s.name for s in playing(default, [heavier])]
    assert "mpc" not in [
        s.name for s in playing(default, [with_plant(SCENARIOS["payload"], PlantOptions(payload=0.5))])
    ]
    assert {p.base_name for p in with_plant(SCENARIOS["unseen_paths"], PlantOptions(payload=0.5)).path_scenarios()} == {
        "unseen_paths"
    }
