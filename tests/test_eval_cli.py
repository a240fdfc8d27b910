"""puma-eval as a new user meets it: the summary, the figures asked for, the output folder, a run
folder as --policy, the video's place, YAML errors naming the file, and your own controller."""

from __future__ import annotations

import json
import re
import sys
import textwrap
from pathlib import Path

import pytest
from eval_runs import run

from train.evaluation import cli as evaluate
from train.evaluation import video as video_module
from train.evaluation.progress import Progress
from train.evaluation.scenarios import SCENARIOS

QUICK = ["--scenarios", "circle", "--no-progress"]
WRAPPER = """
from controllers import make_controller


class Delegating:
    '''Only hands every call on to OSC: it must score exactly OSC's row.'''

    def __init__(self):
        self.inner = make_controller("osc")

    def reset(self, trajectories, env_ids=None):
        self.inner.reset(trajectories, env_ids)

    def __call__(self, t, q, dq):
        return self.inner(t, q, dq)


class DelegatingWithTip(Delegating):
    '''Hands the tracker's tip on too: on a tracker's scenario it must score exactly OSC's row.'''

    def __call__(self, t, q, dq, tip_pose=None, tip_velocity=None):
        return self.inner(t, q, dq, tip_pose=tip_pose, tip_velocity=tip_velocity)


class ClaimsSaturated(Delegating):
    '''Says every joint saturated, in a shape no batch has: puma-eval reads no such attribute.'''

    def __call__(self, t, q, dq):
        self.saturated = [[True, True]] * len(q)  # (N, 2), not (N, 3)
        return self.inner(t, q, dq)


class NoReset:
    def __call__(self, t, q, dq):
        return q * 0.0


class WrongShape:
    def reset(self, trajectories, env_ids=None):
        pass

    def __call__(self, t, q, dq):
        return q[:, :2]


GAIN = 3


class Raises:
    def reset(self, trajectories, env_ids=None):
        pass

    def __call__(self, t, q, dq):
        raise KeyError("gain")
"""


RAISES_AT = textwrap.dedent(WRAPPER).splitlines().index('        raise KeyError("gain")') + 1  # in my_ctrl.py


def records(out: Path) -> dict[str, dict]:
    return {r["controller"]: r for r in json.loads((out / "scorecard.json").read_text())}


@pytest.fixture
def user_module(tmp_path, monkeypatch) -> Path:
    (tmp_path / "my_ctrl.py").write_text(textwrap.dedent(WRAPPER))
    monkeypatch.chdir(tmp_path)
    monkeypatch.delitem(sys.modules, "my_ctrl", raising=False)  # this test's file, not an earlier test's
    return tmp_path


def scores(row: dict) -> dict:
    return {k: v for k, v in row.items() if k not in ("controller", "wall_s")}


def test_a_wrapper_of_osc_by_module_and_by_file_scores_exactly_osc(user_module, capsys):
    by_module, by_file = user_module / "by_module", user_module / "by_file"
    argv = [*QUICK, "--no-figures", "--out"]
    code, stdout, _ = run(["--controllers", "osc", "my_ctrl:Delegating", *argv, str(by_module)], capsys)
    assert code == 0 and "my_ctrl:Delegating" in stdout
    code, _, _ = run(["--controllers", f"{user_module / 'my_ctrl.py'}:Delegating", *argv, str(by_file)], capsys)
    assert code == 0
    rows = records(by_module)
    assert set(rows) == {"osc", "my_ctrl:Delegating"} and set(records(by_file)) == {"my_ctrl:Delegating"}
    assert scores(rows["my_ctrl:Delegating"]) == scores(rows["osc"])
    assert scores(records(by_file)["my_ctrl:Delegating"]) == scores(rows["osc"])  # a file's row: file:ATTR


def test_a_saturated_attribute_of_any_shape_changes_nothing_in_the_row(user_module, capsys):
    out = user_module / "out"
    code, _, _ = run(
        ["--controllers", "osc", "my_ctrl:ClaimsSaturated", *QUICK, "--no-figures", "--out", str(out)], capsys
    )
    assert code == 0
    rows = records(out)
    assert scores(rows["my_ctrl:ClaimsSaturated"]) == scores(rows["osc"])


def test_a_controller_that_takes_the_tip_gets_the_trackers_tip(user_module, capsys):
    out = user_module / "tracker"
    argv = ["--scenarios", "pumasim_tracker", "--no-progress", "--no-figures", "--out", str(out)]
    code, _, _ = run(["--controllers", "osc", "my_ctrl:Delegating", "my_ctrl:DelegatingWithTip", *argv], capsys)
    assert code == 0
    rows = {(r["controller"], r["scenario"]): r for r in json.loads((out / "scorecard.json").read_text())}
    osc = rows["osc", "pumasim_tracker"]
    assert scores(rows["my_ctrl:DelegatingWithTip", "pumasim_tracker"]) == scores(osc)
    # without the keywords it closes its loop through the seed's chain: what OSC does with encoders alone
    assert rows["my_ctrl:Delegating", "pumasim_tracker"]["rms_position_error_mm"] > 10 * osc["rms_position_error_mm"]


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("my_ctrl:NoReset", "controller my_ctrl:NoReset: a NoReset has no reset(); the protocol is "
         "reset(trajectories, env_ids=None) and __call__(t, q, dq) -> (N, 3) torques [Nm]"),
        ("my_ctrl:WrongShape", "controller my_ctrl:WrongShape: returned torques of shape (1, 2), expected (1, 3) [Nm]"),
        ("my_ctrl:Raises", "controller my_ctrl:Raises: calling it with t, q, dq raised KeyError: 'gain' "
         f"(at my_ctrl.py:{RAISES_AT}, in __call__)"),
        ("my_ctrl:Absent", "controller my_ctrl:Absent: my_ctrl has no attribute 'Absent'"),
        ("my_ctrl:GAIN", "controller my_ctrl:GAIN: GAIN is not a class or factory (type int)"),
        ("no_such_module:X", "controller no_such_module:X: no module 'no_such_module' in the current folder or on "
         "PYTHONPATH"),
        ("missing.py:X", "controller missing.py:X: no such file missing.py"),
    ],
)  # fmt: skip
def test_a_controller_that_breaks_the_protocol_is_one_line(user_module, capsys, name, message):
    code, _, err = run(["--controllers", name, *QUICK, "--out", str(user_module / "out")], capsys)
    assert code == 2
    assert err == f"puma-eval: error: {message}\n"
    assert not (user_module / "out" / "scorecard.json").exists()


def test_a_restricted_run_draws_only_its_comparison(tmp_path, capsys):
    out = tmp_path / "out"
    code, _, _ = run(["--controllers", "osc", *QUICK, "--out", str(out)], capsys)
    assert code == 0
    assert sorted(p.name for p in out.glob("*.png")) == ["comparison.png"]


@pytest.mark.parametrize("bad", ["a_file", "a_file/below"])
def test_out_naming_a_file_or_a_path_under_one_is_one_line(tmp_path, capsys, bad):
    (tmp_path / "a_file").write_text("keep me")
    code, _, err = run(["--controllers", "osc", *QUICK, "--out", str(tmp_path / bad)], capsys)
    assert code == 2 and err.count("\n") == 1
    where = "is a file" if bad == "a_file" else f"lies under {tmp_path / 'a_file'}, which is a file"
    assert err == f"puma-eval: error: --out {tmp_path / bad}: {where}; give a folder (it is made when missing)\n"
    assert (tmp_path / "a_file").read_text() == "keep me"


def test_policy_takes_a_run_folder_and_says_what_a_folder_lacks(tmp_path, capsys):
    empty = tmp_path / "runs" / "sac_smoke"
    (empty / "seed_0").mkdir(parents=True)
    (empty / "seed_0" / "model.zip").write_bytes(b"")
    code, _, err = run(["--policy", str(empty), *QUICK, "--out", str(tmp_path / "out")], capsys)
    assert code == 2
    assert err == f"puma-eval: error: --policy {empty}: the folder holds no model.zip; its seed runs have one: seed_0\n"
    from train.evaluation.specs import POLICIES_DIR, policy_spec

    spec = policy_spec(POLICIES_DIR / "sac_torque")  # a policy folder: its model.zip, with its config.yaml
    assert spec.name == "sac_torque" and spec.path == (POLICIES_DIR / "sac_torque" / "model.zip").resolve()
    assert spec.env_overrides.get("observe_error_integral") is True


def test_a_relative_video_path_lies_in_the_output_folder(tmp_path, capsys, monkeypatch):
    def fake_video(path, spec, scenario, seed, model=None, progress=None):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"GIF89a")
        return path

    monkeypatch.setattr(evaluate, "write_video", fake_video)
    monkeypatch.setattr(evaluate, "check_video_path", lambda path: ".gif")
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    code, stdout, _ = run(
        ["--controllers", "osc", *QUICK, "--no-figures", "--video", "v.gif", "--out", str(out)], capsys
    )
    assert code == 0 and (out / "v.gif").is_file() and not (tmp_path / "v.gif").exists()
    assert re.search(rf"wrote 4 files in [\d.]+ s to {re.escape(str(out))}:\n  .*v\.gif\n", stdout)
    assert video_module.VIDEO_FPS == 25


def filmed(argv: list[str], tmp_path, capsys, monkeypatch) -> list[tuple]:
    """The (controller spec, scenario) of each video a run of ``argv`` films, its episodes not played."""
    videos = []

    def fake_video(path, spec, scenario, seed, model=None, progress=None):
        videos.append((spec, scenario))
        return path

    monkeypatch.setattr(evaluate, "write_video", fake_video)
    monkeypatch.setattr(evaluate, "check_video_path", lambda path: ".gif")
    monkeypatch.setattr(evaluate, "evaluate", lambda *args, **kwargs: ([], {}))
    monkeypatch.setattr(evaluate, "write_scorecard", lambda out, records: {})
    monkeypatch.setattr(evaluate, "format_summary", lambda records, scorecard, width: "")
    common = ["--no-figures", "--no-progress", "--video", "v.gif", "--out", str(tmp_path / "out")]
    assert run([*argv, *common], capsys)[0] == 0
    return videos


def test_the_video_of_a_path_set_films_its_first_path(tmp_path, capsys, monkeypatch):
    videos = filmed(["--controllers", "osc", "--scenarios", "unseen_paths"], tmp_path, capsys, monkeypatch)
    (first, *_) = SCENARIOS["unseen_paths"].path_scenarios()
    assert [s.env_kwargs["trajectory"] for _, s in videos] == [first.env_kwargs["trajectory"]]  # not C4


def test_the_video_films_osc_where_the_run_has_it_after_another_controller(tmp_path, capsys, monkeypatch):
    videos = filmed(["--controllers", "spline_pd", "osc", "--scenarios", "circle"], tmp_path, capsys, monkeypatch)
    assert [spec.name for spec, _ in videos] == ["osc"]


def test_a_broken_trajectory_file_names_the_file_and_line(tmp_path, capsys):
    path = tmp_path / "path.yaml"
    path.write_text("type: circle\ncenter: [0.6, 0.35\nradius: 0.1\n")
    code, _, err = run(["--trajectory", str(path), "--out", str(tmp_path / "out")], capsys)
    assert code == 2
    assert err.startswith(f"puma-eval: error: --trajectory {path}: not valid YAML (line 3, column 7: ")
    assert "<unicode string>" not in err and err.count("\n") == 1


def test_the_help_states_no_run_time_it_has_not_measured(capsys):
    with pytest.raises(SystemExit):
        evaluate.main(["--help"])
    text = capsys.readouterr().out
    assert "about a minute" not in text and "python -m benchmarks --only eval" in text
    assert "MODULE:ATTR" in text and "--figures" in text


def test_the_help_keeps_each_scenario_name_apart_from_its_description(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")  # each scenario on one line
    with pytest.raises(SystemExit):
        evaluate.main(["--help"])
    text = capsys.readouterr().out
    for name, scenario in SCENARIOS.items():
        assert re.search(rf"^  {name} {{2,}}{re.escape(scenario.description)}$", text, re.MULTILINE), name


def test_progress_is_off_when_stderr_is_not_a_terminal(tmp_path):
    with open(tmp_path / "log", "w") as stream:
        progress = Progress(enabled=True, stream=stream)
        progress.task("a stage", 10)
        progress.update(5)
        progress.close()
    assert not progress.enabled and (tmp_path / "log").read_text() == ""


def test_progress_on_a_terminal_shows_the_stage(tmp_path):
    class Terminal:
        def __init__(self):
            self.text = []

        def isatty(self):
            return True

        def write(self, s):
            self.text.append(s)

        def flush(self):
            pass

    terminal = Terminal()
    with Progress(enabled=True, stream=terminal) as progress:  # type: ignore[arg-type]
        progress.task("osc (1/1): 7 episodes", 2000)
        progress.set(2000)
    text = "".join(terminal.text)
    assert "osc (1/1): 7 episodes" in text and "/2000 " in text  # the stage and its total steps


def test_the_documented_example_controller_is_scored(tmp_path, capsys):
    example = Path(__file__).resolve().parents[1] / "docs" / "examples" / "my_controller.py"
    out = tmp_path / "out"
    code, stdout, _ = run(
        ["--controllers", f"{example}:ComputedTorquePD", *QUICK, "--no-figures", "--out", str(out)], capsys
    )
    assert code == 0
    row = records(out)["my_controller:ComputedTorquePD"]
    assert row["steps"] == 500 and not row["terminated"] and 0.0 < row["rms_position_error_mm"] < 20.0
    # Cut in the middle to the summary's column, keeping the class; whole under the table and in the scorecard.
    assert " my_contr…:ComputedTorquePD " in stdout and "\n 1  my_controller:ComputedTorquePD\n" in stdout


def test_a_shipped_policy_is_described_without_the_machines_path():
    from train.evaluation.specs import POLICIES_DIR, policy_spec

    described = policy_spec(POLICIES_DIR / "sac_torque").describe()
    assert described == "sac_torque (SAC, torque, shipped: policies/sac_torque/model.zip)"


def test_a_policy_line_too_long_for_the_summary_puts_its_path_below():
    from train.evaluation.cli import policy_lines
    from train.evaluation.specs import POLICIES_DIR, policy_spec

    assert policy_lines(policy_spec(POLICIES_DIR / "sac_torque"), 100) == [
        "learned policy sac_torque (SAC, torque, shipped: policies/sac_torque/model.zip)"
    ]
    assert policy_lines(policy_spec(POLICIES_DIR / "sac_torque"), 64) == [
        "learned policy sac_torque (SAC, torque,",
        "    shipped: policies/sac_torque/model.zip)",
    ]
    assert policy_lines(policy_spec(POLICIES_DIR / "sac_residual"), 100) == [
        "learned policy sac_residual (SAC, residual on osc_observer, scale 0.1,",
        "    shipped: policies/sac_residual/model.zip)",
    ]


def test_a_reader_that_goes_away_is_no_traceback(tmp_path, monkeypatch):
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "train.evaluation", "--controllers", "osc", *QUICK, "--no-figures"]
    proc = subprocess.Popen([*cmd, "--out", str(tmp_path / "out")], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None
    proc.stdout.close()  # as `| head -0` does: the summary meets a closed pipe
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0 and b"Traceback" not in err
    assert (tmp_path / "out" / "scorecard.json").is_file()
