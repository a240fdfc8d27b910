"""puma-eval's bad inputs a new user meets, each one line on stderr and nothing left behind: a file
that is no model, an output folder it cannot write, a run that fails or is interrupted after the
folder was made, names that select nothing, and the protocol's optional ``fallback``."""

from __future__ import annotations

import json
import re
import textwrap
from pathlib import Path

import numpy as np
import pytest
from eval_runs import run

from puma_env import memory
from puma_env.trajectories import preset
from train.evaluation import cli as evaluate
from train.evaluation import run_size
from train.evaluation.batches import evaluate as play_all
from train.evaluation.run_size import STEP_BYTES, log_bytes
from train.evaluation.scenarios import SCENARIOS
from train.evaluation.specs import POLICIES_DIR, ControllerSpec, UsageError, policy_spec
from train.evaluation.user_controllers import user_spec

QUICK = ["--controllers", "osc", "--scenarios", "circle", "--no-progress", "--no-figures"]
FALLBACK = """
import numpy as np
from controllers import make_controller


class EveryStepAFallback:
    '''OSC that says each torque was a fallback: the scorecard counts every step.'''

    def __init__(self):
        self.osc = make_controller("osc")
        self.fallback = np.zeros(0, dtype=bool)  # the attribute says: this controller has fallbacks

    def reset(self, trajectories, env_ids=None):
        self.osc.reset(trajectories, env_ids)

    def __call__(self, t, q, dq):
        self.fallback = np.ones(len(t), dtype=bool)
        return self.osc(t, q, dq)


class WrongFallback(EveryStepAFallback):
    def __call__(self, t, q, dq):
        tau = super().__call__(t, q, dq)
        self.fallback = np.ones(len(t) + 4, dtype=bool)
        return tau


class ReturnsNone(EveryStepAFallback):
    def __call__(self, t, q, dq):
        super().__call__(t, q, dq)
"""


def test_a_sac_file_that_is_no_model_is_one_line_before_anything_runs(tmp_path, capsys):
    not_a_model = tmp_path / "notes.txt"
    not_a_model.write_text("not a zip")
    out = tmp_path / "out"
    code, _, err = run(["--policy", str(not_a_model), *QUICK, "--out", str(out)], capsys)
    assert code == 2
    assert err == f"puma-eval: error: --policy {not_a_model}: not a SB3 model.zip (not a zip archive)\n"
    assert not out.exists()


def test_a_folder_of_models_not_named_model_zip_names_them(tmp_path, capsys):
    best = tmp_path / "runs" / "smoke" / "best"  # what puma-train writes beside its model.zip
    best.mkdir(parents=True)
    (best / "best_model.zip").write_bytes(b"")
    code, _, err = run(["--policy", str(best), *QUICK, "--out", str(tmp_path / "out")], capsys)
    assert code == 2
    hint = "give one of its models as the file: best_model.zip"
    assert err == f"puma-eval: error: --policy {best}: the folder holds no model.zip; {hint}\n"


def test_a_learned_policy_named_as_another_controller_says_how_to_rename_it(tmp_path):
    model = POLICIES_DIR / "sac_torque" / "model.zip"
    (tmp_path / "osc").mkdir()
    (tmp_path / "osc" / "model.zip").write_bytes(model.read_bytes())
    rename = "a learned policy is named after its model's folder: give one a folder of another name"
    with pytest.raises(UsageError) as raised:
        evaluate.select_controllers(["osc"], [], [policy_spec(tmp_path / "osc")], True)
    assert str(raised.value) == (
        f"two controllers are named 'osc' (a built-in controller, {tmp_path / 'osc' / 'model.zip'}); {rename}"
    )


def test_the_best_models_of_two_runs_are_named_after_their_runs(tmp_path):
    model = (POLICIES_DIR / "sac_torque" / "model.zip").read_bytes()
    for name in ("run_a", "run_b"):
        (tmp_path / name / "best").mkdir(parents=True)
        (tmp_path / name / "best" / "best_model.zip").write_bytes(model)  # what puma-train writes
        (tmp_path / name / "model.zip").write_bytes(model)
    given = [policy_spec(tmp_path / name / "best" / "best_model.zip") for name in ("run_a", "run_b")]
    given.append(policy_spec(tmp_path / "run_a"))  # the run's last model, beside its best
    assert [s.name for s in given] == ["run_a.best", "run_b.best", "run_a"]
    chosen, _ = evaluate.select_controllers(["run_b.best", "run_b.best@pumasim"], [], given, True)
    assert [s.name for s in chosen] == ["run_b.best", "run_b.best@pumasim", "run_a.best", "run_a"]
    assert chosen[0].path == (tmp_path / "run_b" / "best" / "best_model.zip").resolve()


def test_two_best_models_of_one_name_say_to_rename_a_run_not_the_best_folder(tmp_path):
    # Before: "named after its model's folder: give one a folder of another name", where the name is
    # the run folder's, and a best/ folder renamed loses the run's config.yaml (its action mode).
    model = (POLICIES_DIR / "sac_torque" / "model.zip").read_bytes()
    for group in ("a", "b"):
        (tmp_path / group / "seed_0" / "best").mkdir(parents=True)
        (tmp_path / group / "seed_0" / "best" / "best_model.zip").write_bytes(model)
    given = [policy_spec(tmp_path / group / "seed_0" / "best" / "best_model.zip") for group in ("a", "b")]
    with pytest.raises(UsageError) as raised:
        evaluate.select_controllers(None, [], given, True)
    first, second = (spec.path for spec in given)
    rename = (
        "a run's best model and checkpoints are named after the run's folder: give one run a folder of another name"
    )
    assert str(raised.value) == f"two controllers are named 'seed_0.best' ({first}, {second}); {rename}"


def test_the_checkpoints_of_two_runs_are_named_after_their_runs_and_steps(tmp_path):
    model = (POLICIES_DIR / "sac_torque" / "model.zip").read_bytes()
    for name, steps in (("run_a", 100), ("run_a", 200), ("run_b", 100)):
        (tmp_path / name / "checkpoints").mkdir(parents=True, exist_ok=True)
        (tmp_path / name / "checkpoints" / f"sac_{steps}_steps.zip").write_bytes(model)  # what puma-train writes
    given = [policy_spec(path) for path in sorted(tmp_path.glob("*/checkpoints/*.zip"))]
    assert [s.name for s in given] == ["run_a.sac_100_steps", "run_a.sac_200_steps", "run_b.sac_100_steps"]
    chosen, _ = evaluate.select_controllers(["run_b.sac_100_steps"], [], given, True)
    assert chosen[0].path == (tmp_path / "run_b" / "checkpoints" / "sac_100_steps.zip").resolve()


def test_the_same_model_given_twice_is_scored_once():
    policy = POLICIES_DIR / "sac_torque"
    twice = [policy_spec(policy), policy_spec(policy / "model.zip")]  # its folder, and its file
    chosen, _ = evaluate.select_controllers(["osc"], [], twice, True)
    assert [s.name for s in chosen] == ["osc", "sac_torque"]


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs a folder no one can write into: /proc")
def test_an_output_folder_it_cannot_write_into_is_one_line_before_anything_runs(capsys, monkeypatch):
    ran = []
    monkeypatch.setattr(evaluate, "evaluate", lambda *a, **k: ran.append(1))
    code, _, err = run([*QUICK, "--out", "/proc"], capsys)
    assert code == 2 and not ran
    assert err.startswith("puma-eval: error: --out /proc: cannot write into the folder (") and err.count("\n") == 1


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs a folder no one can write into: /proc")
@pytest.mark.parametrize(
    ("video", "folder", "problem"),
    [("/proc/v.gif", "new", "cannot write into /proc ("), ("scorecard.json/v.gif", "kept", "scorecard.json is a file")],
)
def test_a_video_path_it_cannot_write_is_one_line_before_anything_runs(
    tmp_path, capsys, monkeypatch, video, folder, problem
):
    ran = []
    monkeypatch.setattr(evaluate, "evaluate", lambda *a, **k: ran.append(1))
    monkeypatch.setattr(evaluate, "check_video_path", lambda path: ".gif")
    (tmp_path / "kept").mkdir()
    (tmp_path / "kept" / "scorecard.json").write_text("[]")  # an earlier run's
    out = tmp_path / folder
    code, _, err = run([*QUICK, "--video", video, "--out", str(out)], capsys)
    target = Path(video) if video.startswith("/") else out / video
    assert code == 2 and not ran and err.startswith(f"puma-eval: error: --video {target}: ") and problem in err
    assert not (tmp_path / "new").exists() and (tmp_path / "kept" / "scorecard.json").read_text() == "[]"


def test_a_video_path_that_is_a_folder_is_one_line_before_anything_runs(tmp_path, capsys, monkeypatch):
    ran = []
    monkeypatch.setattr(evaluate, "evaluate", lambda *a, **k: ran.append(1))
    monkeypatch.setattr(evaluate, "check_video_path", lambda path: ".gif")
    (tmp_path / "v.gif").mkdir()
    code, _, err = run([*QUICK, "--video", str(tmp_path / "v.gif"), "--out", str(tmp_path / "new")], capsys)
    assert code == 2 and not ran
    assert err == f"puma-eval: error: --video {tmp_path / 'v.gif'} is a folder; give a file path\n"
    assert not (tmp_path / "new").exists()  # the run's folder made for it is removed again


def test_a_write_that_fails_during_the_run_is_one_line(tmp_path, capsys, monkeypatch):
    def disk_full(folder, records):
        raise OSError(28, "No space left on device", str(Path(folder) / ".scorecard.json.x.tmp"))

    monkeypatch.setattr(evaluate, "write_scorecard", disk_full)
    out = tmp_path / "out"
    code, _, err = run([*QUICK, "--out", str(out)], capsys)
    assert code == 2
    assert err == f"puma-eval: error: cannot write into {out} (No space left on device)\n"
    assert not out.exists()  # the folder this run made, empty, is gone again


def test_a_run_that_fails_leaves_no_empty_folder_behind(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fb_ctrl.py").write_text(textwrap.dedent(FALLBACK))
    argv = ["--controllers", "fb_ctrl:ReturnsNone", "--scenarios", "circle", "--no-progress"]
    code, _, err = run(argv, capsys)  # the default folder: runs/eval-...
    assert code == 2 and err == "puma-eval: error: controller fb_ctrl:ReturnsNone: returned None, not torques\n"
    assert not (tmp_path / "runs").exists()
    kept = tmp_path / "kept"
    (kept / "old").mkdir(parents=True)  # a folder the user made is left as it was
    assert run([*argv, "--out", str(kept / "new" / "deeper")], capsys)[0] == 2
    assert sorted(p.name for p in kept.iterdir()) == ["old"]
    assert run([*argv, "--out", str(kept)], capsys)[0] == 2 and kept.is_dir()


def test_an_interrupted_run_is_one_line_and_exit_130(tmp_path, capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(evaluate, "evaluate", interrupted)
    out = tmp_path / "out"
    code, _, err = run([*QUICK, "--out", str(out)], capsys)
    assert code == 130 and err == "puma-eval: interrupted; nothing written\n"
    assert not out.exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--scenarios", ","], "--scenarios names no scenario"),
        (["--controllers", ","], "--controllers names no controller"),
        (["--controllers", "nominal"], "unknown controller(s) nominal (a scenario: --scenarios nominal); valid: "),
        (["--scenarios", "osc"], "unknown scenario(s) osc (a controller: --controllers osc); valid: "),
        (["--controllers", "OSC", "oscc"], "unknown controller(s) OSC (did you mean osc?), oscc (did you mean osc?); "),
        (["--scenarios", "nominl"], "unknown scenario(s) nominl (did you mean nominal?); valid: nominal, "),
        (["--controllers", "nosuch@pumasim"], "controller nosuch@pumasim: NAME nosuch is no baseline or learned "
         "policy; NAME@MODEL takes one of osc, "),
        (["--controllers", "osc@"], "controller osc@: no MODEL after '@'; NAME@MODEL takes seed, pumasim or a "
         "model file"),
    ],
)  # fmt: skip
def test_names_that_select_nothing_say_so(argv, message, tmp_path, capsys):
    out = tmp_path / "out"
    code, _, err = run([*argv, "--out", str(out)], capsys)
    assert code == 2 and err.startswith(f"puma-eval: error: {message}") and err.count("\n") == 1
    assert not out.exists()


def test_a_list_flag_given_twice_keeps_both_lists():
    argv = ["--controllers", "osc", "--controllers", "spline_pd", "mpc", "--scenarios", "nominal", "--scenarios"]
    args = evaluate.build_parser().parse_args([*argv, "circle", "--seeds", "0", "--seeds", "1"])
    assert args.controllers == ["osc", "spline_pd", "mpc"] and args.scenarios == ["nominal", "circle"]
    assert args.seeds == [0, 1]


def test_all_with_other_scenario_names_is_every_scenario(tmp_path, capsys):
    assert evaluate.select_scenarios(["all", "nominal"]) == evaluate.select_scenarios(["all"])


def test_a_user_controllers_fallback_is_counted_and_checked(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fb_ctrl.py").write_text(textwrap.dedent(FALLBACK))
    argv = ["--no-progress", "--no-figures", "--json", "--out", str(tmp_path / "out")]
    user = "fb_ctrl:EveryStepAFallback"
    for controllers, scenarios in (([user], ["circle", "nominal"]), (["osc", user], ["circle"])):  # alone, shared
        code, stdout, _ = run(["--controllers", *controllers, "--scenarios", *scenarios, *argv], capsys)
        assert code == 0
        rows = {(r["controller"], r["scenario"]): r for r in json.loads(stdout)}
        assert rows[user, "circle"]["solver_fallbacks"] == 500  # counted while C1 ran, not C4's 2000 steps
        assert all(r["solver_fallbacks"] == r["steps"] for (name, _), r in rows.items() if name == user)
        assert all("solver_fallbacks" not in r for (name, _), r in rows.items() if name == "osc")
    wrong = user_spec("fb_ctrl:WrongFallback").build()
    wrong.reset([preset("circle")])
    message = "controller fb_ctrl:WrongFallback: fallback of shape (5,), expected (1,) (bool)"
    with pytest.raises(UsageError, match=re.escape(message)):
        wrong(np.zeros(1), np.zeros((1, 3)), np.zeros((1, 3)))


def test_log_bytes_are_the_bytes_of_the_logs_a_run_keeps():
    osc = ControllerSpec("osc")
    _, logs = play_all([osc], [SCENARIOS["circle"]], [0], progress=False)
    log = logs[("osc", "circle", 0)]
    arrays = [v for v in vars(log).values() if isinstance(v, np.ndarray)]
    assert log.steps == 500 and sum(a.nbytes for a in arrays) == 500 * STEP_BYTES == log_bytes(
        [osc], [SCENARIOS["circle"]], 1
    )
    # One batch: 2 controllers x 2 scenarios x 2 seeds, every env logged for the longest episode (C4's).
    specs = [osc, ControllerSpec("osc_observer")]
    assert log_bytes(specs, [SCENARIOS["circle"], SCENARIOS["nominal"]], 2) == 8 * 2000 * STEP_BYTES
    # A tracker is a batch of its own (sensors differ; 2000 steps); a policy at 50 Hz logs half the steps.
    assert log_bytes(specs, [SCENARIOS["circle"], SCENARIOS["pumasim_tracker"]], 1) == 2 * (500 + 2000) * STEP_BYTES
    at_50_hz = ControllerSpec("slow", "learned", Path("model.zip"), {"control_dt": 0.02})
    assert log_bytes([at_50_hz], [SCENARIOS["nominal"]], 3) == 3 * 1000 * STEP_BYTES


def test_a_run_whose_logs_do_not_fit_in_memory_is_one_line_before_anything_runs(capsys, monkeypatch):
    ran = []
    monkeypatch.setattr(evaluate, "evaluate", lambda *a, **k: ran.append(1))
    monkeypatch.setattr(memory, "available_memory", lambda: 2**30)
    code, _, err = run([*QUICK, "--n-seeds", "100000000"], capsys)
    assert code == 2 and not ran
    assert err == (
        "puma-eval: error: 100000000 seeds of 1 scenario(s) and 1 controller(s) log at least "
        f"{500 * 100_000_000 * STEP_BYTES / 2**30:.3g} GiB of episode data, more than the 1 GiB of memory "
        "available: use fewer seeds, scenarios or controllers\n"
    )
    assert run_size.size_problem([ControllerSpec("osc")], [SCENARIOS["circle"]], 10**8, None) is None  # not known


def test_a_learned_policy_named_without_sb3_is_one_line_and_the_default_run_skips_it_saying_so():
    # Before: a named policy was skipped, and alone it left only "no controller left to run".
    from train.evaluation.selection import select_controllers
    from train.evaluation.specs import discover_policies

    shipped, _ = discover_policies()
    message = (
        "the learned policies sac_torque need stable_baselines3, which is not installed (pip install 'puma-env[rl]')"
    )
    with pytest.raises(UsageError, match=re.escape(message)):
        select_controllers(["osc", "sac_torque"], shipped, [], has_sb3=False)
    chosen, notes = select_controllers(None, shipped, [], has_sb3=False)
    assert [s.kind for s in chosen] == ["analytic"] * 7 and len(shipped) == 4
    assert notes == [
        "stable_baselines3 is not installed (pip install 'puma-env[rl]'): skipping the learned policies "
        + ", ".join(s.name for s in shipped)
    ]


def test_a_run_of_the_default_controllers_on_a_trajectory_says_which_it_leaves_out(tmp_path, capsys, monkeypatch):
    # Before: the MPC (and the tracker's policy) left a --trajectory run without a word.
    monkeypatch.setattr(evaluate, "evaluate", lambda *args, **kwargs: (_ for _ in ()).throw(KeyboardInterrupt))
    code, out, _ = run(
        ["--trajectory", "square", "--no-figures", "--no-progress", "--out", str(tmp_path / "o")], capsys
    )
    assert code == 130
    assert "left out: mpc (it plays only nominal, circle unless named in --controllers)\n" in out
    line = "left out: ppo_torque_tracker (it plays only pumasim, pumasim_tracker unless named in --controllers)"
    assert f"{line}\n" in out and len(line) <= 100


def test_a_controllers_py_hidden_by_the_installed_package_says_to_name_the_file(tmp_path, monkeypatch):
    # Before: "controllers has no attribute 'TaskPD'", not saying which controllers was imported.
    from train.evaluation.user_controllers import load_factory

    monkeypatch.chdir(tmp_path)
    (tmp_path / "controllers.py").write_text("class TaskPD:\n    pass\n")
    import controllers

    hint = f"(the controllers imported is {controllers.__file__}, not ./controllers.py: name the file, "
    with pytest.raises(UsageError, match=re.escape(f"controllers has no attribute 'TaskPD' {hint}")):
        load_factory("controllers:TaskPD")
    assert load_factory("./controllers.py:TaskPD").__name__ == "TaskPD"


def test_two_controllers_of_files_with_one_name_are_refused_not_merged_into_one_row(tmp_path, capsys):
    # Before: both were scored as ctrl:C, the second's records overwriting the first's.
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "ctrl.py").write_text("from controllers import OperationalSpaceController as C\n")
    first, second = str(tmp_path / "a" / "ctrl.py:C"), str(tmp_path / "b" / "ctrl.py:C")
    code, _, err = run(["--controllers", first, second, *QUICK[2:], "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and not (tmp_path / "out").exists()
    assert err == (
        f"puma-eval: error: {first} and {second} are both scored as 'ctrl:C' (a file's controller is named "
        "FILE:ATTR after the file's name): name it once, or give one file another name\n"
    )


@pytest.mark.parametrize(
    ("stage", "argv"),
    [("run_plan", QUICK), ("policy_lines", ["--controllers", "osc", "sac_torque", "--scenarios", "circle"])],
    ids=["checking the command line", "printing the policies, its folder made"],
)
def test_a_ctrl_c_before_the_run_is_one_line_and_leaves_no_folder(stage, argv, tmp_path, capsys, monkeypatch):
    # Before: a traceback. The 0.3 s between the imports and the run (the policies found, the command
    # line checked, the folder made) had no handler; the launcher's covers only the imports.
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(evaluate, stage, interrupted)
    out = tmp_path / "out"
    code, _, err = run([*argv, "--no-progress", "--out", str(out)], capsys)
    assert code == 130 and err == "puma-eval: interrupted before the run began; nothing was run\n"
    assert not out.exists()


def test_a_ctrl_c_after_the_run_says_its_files_are_written(tmp_path, capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(evaluate, "format_summary", interrupted)  # as the summary is printed
    out = tmp_path / "out"
    code, _, err = run([*QUICK, "--out", str(out)], capsys)
    assert code == 130 and err == f"puma-eval: interrupted after the run; its 3 files are written to {out}\n"
    assert sorted(p.name for p in out.iterdir()) == ["scorecard.csv", "scorecard.json", "scorecard.md"]
