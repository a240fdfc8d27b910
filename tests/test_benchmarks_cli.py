"""The benchmarks' and studies' command lines: a bad argument is one usage line, refused before any
measurement; the usage line names the command a user types."""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import pytest
from messages import usage_line


def never_measured(*args, **kwargs):
    raise AssertionError("measured before refusing the argument")


@pytest.mark.parametrize("module", ["benchmarks.__main__", "benchmarks.mpc_call"])
def test_json_path_that_is_a_folder_is_refused_before_the_run(module, tmp_path, capsys, monkeypatch):
    import importlib

    entry = importlib.import_module(module)
    monkeypatch.setattr(entry, "run" if hasattr(entry, "run") else "measure", never_measured)
    prog = "python -m benchmarks" + ("" if module.endswith("__main__") else ".mpc_call")
    line = usage_line(entry.main, ["--json", str(tmp_path)], capsys)
    assert line == f"{prog}: error: --json {tmp_path} is a folder; give a file path, e.g. {tmp_path / 'results.json'}"
    (tmp_path / "a-file").write_text("")
    line = usage_line(entry.main, ["--json", str(tmp_path / "a-file" / "r.json")], capsys)
    assert (
        line == f"{prog}: error: --json {tmp_path / 'a-file' / 'r.json'}: {tmp_path / 'a-file'} is a file, not a folder"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]  # nothing written


def test_the_mpc_call_refuses_a_horizon_over_the_bound_before_the_run(tmp_path, capsys, monkeypatch):
    from benchmarks import mpc_call

    monkeypatch.setattr(mpc_call, "measure", never_measured)
    line = usage_line(mpc_call.main, ["--horizon", "101", "--json", str(tmp_path / "r.json")], capsys)
    assert line.startswith("python -m benchmarks.mpc_call: error: --horizon 101: horizon must be a whole number <= 100")
    assert list(tmp_path.iterdir()) == []


def test_the_mpc_call_at_another_horizon_keeps_the_shipped_configs_results(tmp_path, capsys, monkeypatch):
    # Before: --horizon H without --json overwrote benchmarks/results-mpc.json, the shipped config's
    # call times that docs/speed.md quotes, with the times at H.
    from benchmarks import mpc_call

    def measured(horizon=None):
        row = dict.fromkeys(("median_ms", "p99_ms", "max_ms", "cpu_median_ms", "cpu_p99_ms"), 1.0)
        results = {name: {"calls": 1, **row, "fallbacks": 0} for name in mpc_call.CONTROLLERS}
        results["mpc"]["horizon"] = horizon
        meta = {"load_average_start": None, "load_average_end": None}
        return {**results, "meta": meta, "targets": {"median_ms": {"target": 2.0, "met": True}}}

    shipped = tmp_path / "results-mpc.json"
    shipped.write_text("the shipped config's run\n")
    monkeypatch.setattr(mpc_call, "DEFAULT_JSON", shipped)
    monkeypatch.setattr(mpc_call, "measure", measured)
    assert mpc_call.main(["--horizon", "50"]) == 0
    assert shipped.read_text() == "the shipped config's run\n" and "wrote" not in capsys.readouterr().out
    assert mpc_call.main(["--horizon", "50", "--json", str(tmp_path / "h50.json")]) == 0
    assert json.loads((tmp_path / "h50.json").read_text())["mpc"]["horizon"] == 50
    assert mpc_call.main([]) == 0  # the shipped config: its file
    assert json.loads(shipped.read_text())["mpc"]["horizon"] is None


@pytest.mark.parametrize("module", ["observer_variants", "mpc_variants"])
def test_variant_sweeps_refuse_an_unknown_scenario_in_one_line(module, capsys):
    import importlib

    main = importlib.import_module(f"benchmarks.{module}").main
    line = usage_line(main, ["--scenarios", "nominal", "nope"], capsys)
    assert line.startswith(f"python -m benchmarks.{module}: error: unknown scenario(s) nope; valid: nominal, ")


def test_python_cost_refuses_rounds_without_revisions(capsys, monkeypatch):
    import benchmarks.python_cost as python_cost

    monkeypatch.setattr(python_cost, "measure", never_measured)
    line = usage_line(python_cost.main, ["--rounds", "3"], capsys)
    assert (
        line
        == "python -m benchmarks.python_cost: error: --rounds counts the processes per revision: it needs --revisions"
    )


def test_python_cost_refuses_a_revision_that_names_no_commit(capsys, monkeypatch):
    import benchmarks.python_cost as python_cost
    from benchmarks.revisions import commits_of

    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    try:
        commits_of(["HEAD"])
    except subprocess.CalledProcessError:  # a copy of the code outside a git checkout
        pytest.skip("not in a git checkout")
    monkeypatch.setattr(python_cost, "compare", never_measured)
    line = usage_line(python_cost.main, ["--revisions", "no-such-revision", "HEAD", "--rounds", "1"], capsys)
    assert line.startswith("python -m benchmarks.python_cost: error: --revisions: 'no-such-revision' names no commit")


def test_plant_ratios_usage_names_the_command(capsys):
    from train.studies.plant_ratios import main

    with pytest.raises(SystemExit):
        main(["--help"])
    assert capsys.readouterr().out.startswith("usage: python -m train.studies.plant_ratios ")


def test_plant_ratios_are_pumasims_over_the_default_plants(capsys):
    import numpy as np

    from puma_env.model import joint_ranges, load_model, nominal_friction
    from train.studies.plant_ratios import main, mass_diagonal, plant_ratios

    default, pumasim = load_model(plant="default"), load_model(plant="pumasim")
    ratios = plant_ratios(samples=1, seed=3)
    q = np.random.default_rng(3).uniform(*joint_ranges(default).T, (1, 3))
    mass = mass_diagonal(pumasim, q)[0] / mass_diagonal(default, q)[0]
    assert np.array_equal(ratios["M_ii(q)"][0], mass) and np.array_equal(ratios["M_ii(q)"][1], mass)
    for name, k in (("viscous friction", 0), ("Coulomb friction", 1)):
        assert np.array_equal(ratios[name][0], nominal_friction(pumasim)[k] / nominal_friction(default)[k]), name
    assert main(["--samples", "1"]) == 0
    assert capsys.readouterr().out.splitlines()[0].split() == ["pumasim", "/", "default", "joint", "1", "joint", "2",
                                                               "joint", "3"]  # fmt: skip


def test_pumasim_help_says_what_each_command_does(capsys):
    from benchmarks.pumasim.__main__ import main

    with pytest.raises(SystemExit):
        main(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    for command, text in [("geometry", "the log's tip from its q"), ("mass-matrix", "the plants' M and G against"),
                          ("replay", "the step replay's RMS q error"), ("figure", "q(t) of the log")]:  # fmt: skip
        assert f"{command} {text}" in out, command


def test_pumasim_figure_refuses_a_folder_before_drawing(tmp_path, capsys, monkeypatch):
    import benchmarks.pumasim.__main__ as pumasim

    monkeypatch.setattr(pumasim, "cmd_figure", never_measured)
    line = usage_line(pumasim.main, ["figure", str(tmp_path)], capsys)
    assert line == f"python -m benchmarks.pumasim figure: error: PATH {tmp_path} is a folder; give a file path"


def test_pumasim_figure_refuses_a_name_that_is_no_png(tmp_path, capsys, monkeypatch):
    import benchmarks.pumasim.__main__ as pumasim

    monkeypatch.setattr(pumasim, "cmd_figure", never_measured)
    line = usage_line(pumasim.main, ["figure", str(tmp_path / "x.txt")], capsys)
    message = f"PATH {tmp_path / 'x.txt'}: the figure is a PNG, so its name must end in .png"
    assert line == f"python -m benchmarks.pumasim figure: error: {message}"


@pytest.mark.parametrize(
    ("argv", "what"),
    [(["--quick"], "a quick run writes results-quick.json"),
     (["--only", "memory"], "a run of memory alone writes results-memory.json")],
)  # fmt: skip
def test_a_quick_or_partial_run_refuses_the_full_runs_file_however_it_is_spelt(argv, what, capsys, monkeypatch):
    import benchmarks.__main__ as entry

    monkeypatch.setattr(entry, "run", never_measured)
    monkeypatch.chdir(entry.DEFAULT_JSON.parents[1])
    for spelt in ("benchmarks/results.json", str(entry.DEFAULT_JSON)):
        line = usage_line(entry.main, [*argv, "--json", spelt], capsys)
        reason = f"that is the full run's file, which the docs read; {what} without --json"
        assert line == f"python -m benchmarks: error: --json {spelt}: {reason}"


def test_ctrl_c_in_the_benchmarks_writes_nothing_and_says_so(tmp_path, capsys, monkeypatch):
    import benchmarks.__main__ as entry

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(entry, "run", interrupted)
    assert entry.main(["--quick", "--json", str(tmp_path / "r.json")]) == 130
    assert capsys.readouterr().err == "python -m benchmarks: interrupted; nothing written\n"
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    ("argv", "name"),
    [([], "results.json"), (["--only", "eval"], "results-eval.json"), (["--quick"], "results-quick.json"),
     (["--quick", "--only", "vector", "eval"], "results-quick-vector-eval.json")],
)  # fmt: skip
def test_a_quick_run_never_replaces_a_measured_runs_file(argv, name, monkeypatch, capsys):
    import benchmarks.__main__ as entry

    written = []
    monkeypatch.setattr(entry, "run", lambda cfg, mode, only: {"meta": {"mode": mode}, "targets": []})
    monkeypatch.setattr(entry, "write_json", lambda path, results: written.append(path))
    assert entry.main(argv) == 0
    assert written == [entry.DEFAULT_JSON.with_name(name)]
    assert capsys.readouterr().out.endswith(f"written to {written[0]}\n")


@pytest.mark.parametrize(
    ("argv", "message"),
    [(["--envs", "1", "0"], "--envs must be whole numbers >= 1, got 0"),
     (["--calls", "-2"], "--calls must be whole numbers >= 1, got -2"),
     (["--repeats", "0"], "--repeats must be whole numbers >= 1, got 0")],
)  # fmt: skip
def test_nominal_model_names_the_bad_value(argv, message, capsys, monkeypatch):
    import benchmarks.nominal_model as nominal_model

    monkeypatch.setattr(nominal_model, "interleaved", never_measured)
    assert usage_line(nominal_model.main, argv, capsys) == f"python -m benchmarks.nominal_model: error: {message}"


def test_soak_steps_without_the_memory_section_is_refused(capsys, monkeypatch):
    import benchmarks.__main__ as entry

    monkeypatch.setattr(entry, "run", never_measured)
    line = usage_line(entry.main, ["--only", "vector", "eval", "--soak-steps", "100"], capsys)
    message = "--soak-steps sets the memory section's soak, which --only vector eval leaves out"
    assert line == f"python -m benchmarks: error: {message}"


def test_the_eval_ceiling_steps_what_the_run_plays():
    # Before: every controller on every run, the MPC and the tracker's policy included, 1.21 x the
    # physics the default run plays. The committed default run's scorecard says what it played.
    import json
    from pathlib import Path

    from benchmarks.evaluation import ceiling_steps

    records = json.loads((Path(__file__).resolve().parents[1] / "docs" / "results" / "scorecard.json").read_text())
    played = sum(r["steps"] for r in records if r["scenario"] in ("nominal", "circle"))
    assert not any(r["terminated"] for r in records)  # so the planned lengths are the played ones
    assert ceiling_steps(["--scenarios", "nominal", "circle"]) == played == 10 * 2000 + 10 * 500


@pytest.mark.parametrize(
    ("args", "message"),
    [(["--revisions", "HEAD"], "--revisions needs at least two revisions, got ['HEAD']"),
     (["--revisions", "HEAD", "HEAD", "--rounds", "0"], "--rounds must be a whole number >= 1, got 0"),
     (["--revisions", "HEAD", "no-such-revision"], "--revisions: 'no-such-revision' names no commit")],
)  # fmt: skip
def test_eval_revisions_usage_errors(args, message, capsys):
    from benchmarks.eval_revisions import main
    from benchmarks.revisions import commits_of

    if "no-such-revision" in args:
        try:
            commits_of(["HEAD"])
        except (OSError, subprocess.CalledProcessError):  # no git, or a copy outside a git checkout
            pytest.skip("not in a git checkout")

    with pytest.raises(SystemExit) as exit_info:
        main(args)
    assert exit_info.value.code == 2 and message in capsys.readouterr().err  # before any worktree or run


def test_eval_batches_times_each_batch_of_the_run_and_each_processs_share(capsys):
    from benchmarks.eval_batches import main

    assert main(["--args=--controllers osc spline_pd --scenarios nominal"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["episodes", "load", "[s]", "play", "[s]", "batch", "of"]
    episodes, load, play, *names = lines[1].split()
    assert (episodes, float(load), " ".join(names)) == ("2", 0.0, "osc, spline_pd") and float(play) > 0
    assert re.fullmatch(r"this process's batches: [0-9.]+ s; the worker's \(loads included\): 0\.0 s", lines[2])


def test_the_batches_of_a_run_are_read_from_its_arguments_as_puma_eval_reads_them():
    from benchmarks.evaluation import run_batches

    ((group, runs),) = run_batches(["--controllers", "osc", "--trajectory", "square", "--seeds", "0", "1"])
    assert [spec.name for spec in group] == ["osc"]
    assert [(run.scenario.name, run.seed) for run in runs] == [("square", 0), ("square", 1)]
    ((_, runs),) = run_batches(["--controllers", "osc", "--scenarios", "nominal", "--payload", "2"])
    assert runs[0].scenario.env_kwargs["payload"] == 2.0


@pytest.mark.parametrize("module", ["eval_batches", "eval_revisions"])
@pytest.mark.parametrize(
    ("args", "message"),
    [("--controllers nope", "--args: unknown controller(s) nope; valid: osc"),
     ("--bogus", "--args: unrecognized arguments: --bogus"),
     ("--seeds -1", "--args: --seeds must each be a whole number >= 0, got [-1]")],
)  # fmt: skip
def test_eval_benchmarks_refuse_puma_eval_arguments_it_refuses_in_one_line(module, args, message, capsys):
    import importlib

    main = importlib.import_module(f"benchmarks.{module}").main
    with pytest.raises(SystemExit) as exit_info:
        main([*(["--revisions", "HEAD", "HEAD"] if module == "eval_revisions" else []), f"--args={args}"])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and f"python -m benchmarks.{module}: error: {message}" in err


def test_the_benchmarks_log_to_the_stderr_of_the_call(monkeypatch):
    import io
    import sys

    import benchmarks.physics
    from benchmarks.__main__ import run
    from benchmarks.config import QUICK

    monkeypatch.setattr(benchmarks.physics, "ceiling", lambda cfg: {})
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)  # as pytest's capture does, after the module's import
    run(QUICK, "quick", only=("ceiling",))
    assert stream.getvalue().startswith("[benchmarks] ceiling ...\n[benchmarks] ceiling done in ")


@pytest.mark.parametrize(
    ("module", "sections"),
    [
        ("physics", ["ceiling", "env_step"]),
        ("closed_loop", ["closed_loop"]),
        ("vector", ["vector"]),
        ("training", ["training"]),
        ("evaluation", ["eval"]),
    ],
)
def test_a_section_module_run_alone_runs_its_sections(module, sections, monkeypatch):
    # Before: python -m benchmarks.vector ran nothing and exited 0.
    import runpy
    import sys
    import warnings

    import benchmarks.__main__ as entry

    calls = []
    monkeypatch.setattr(entry, "main", lambda argv: calls.append(argv) or 0)
    monkeypatch.setattr(sys, "argv", [f"{module}.py", "--quick"])
    with pytest.raises(SystemExit) as exit_code, warnings.catch_warnings():
        warnings.filterwarnings("ignore", "'.*' found in sys.modules", RuntimeWarning)  # imported in this process
        runpy.run_module(f"benchmarks.{module}", run_name="__main__")
    assert exit_code.value.code == 0
    assert calls == [["--only", *sections, "--quick"]]  # as python -m benchmarks --only ... --quick
