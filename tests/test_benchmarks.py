"""The benchmark entry point: its quick mode produces every figure and valid JSON (never a speed)."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import pytest
from messages import exactly

# benchmarks/ is a tool of the repository, not an installed package: pytest's pythonpath = ["."]
from benchmarks.config import QUICK, BenchConfig
from benchmarks.report import FIGURES, TARGETS, lookup, missing_figures, write_json

REPO = Path(__file__).resolve().parents[1]
# Below the quick mode's sizes, closed loops on the short path: these tests check that every section
# runs and reports, never a rate, and the entry point runs in this process (its imports are the suite's).
# The closed loop's N differs from the batch's, so its ceiling must be its own.
TINY = replace(
    QUICK, repeats=1, warmup_steps=10, ceiling_steps=200, env_steps=60, vector_steps=5, vector_repeats=1,
    batch_num_envs=2, closed_loop_num_envs=3, sac_total_steps=120, sac_learning_starts=100, rollout_steps=200,
    soak_samples=2,
)  # fmt: skip


def on_the_short_path(patch: pytest.MonkeyPatch) -> None:
    """The closed loops on C1 (500 steps) instead of C4 (2000 steps), most of the quick mode's time."""
    import benchmarks.closed_loop as closed_loop
    import benchmarks.vector as vector

    make_vec = vector.make_vec

    def on_c1(num_envs: int, **kwargs):
        return make_vec(num_envs, **({**kwargs, "trajectory": "circle"} if "trajectory" in kwargs else kwargs))

    patch.setattr(closed_loop, "SCENARIO", "circle")
    patch.setattr(vector, "make_vec", on_c1)


@pytest.fixture(scope="module")
def quick_results(tmp_path_factory) -> tuple[dict, str]:
    """``python -m benchmarks --quick --soak-steps 500 --json PATH``, at the TINY sizes."""
    import benchmarks.__main__ as entry

    path = tmp_path_factory.mktemp("bench") / "results.json"
    temp_dir = tmp_path_factory.mktemp("temp_dir")
    stdout = io.StringIO()
    with pytest.MonkeyPatch.context() as patch, contextlib.redirect_stdout(stdout):
        patch.setattr(entry, "QUICK", TINY)
        patch.setattr(tempfile, "tempdir", str(temp_dir))  # where SB3 puts a logger's folder
        patch.delenv("SB3_LOGDIR", raising=False)
        on_the_short_path(patch)
        code = entry.main(["--quick", "--soak-steps", "500", "--json", str(path)])
    assert code == 0, stdout.getvalue()[-3000:]
    assert not list(path.parent.glob(".*.tmp")), "the atomic write left its temp file behind"
    assert not list(temp_dir.glob("SB3-*")), "a SAC run left SB3's empty log folder in the temp dir"
    return json.loads(path.read_text()), stdout.getvalue()


def test_quick_mode_produces_every_figure(quick_results):
    results, stdout = quick_results
    assert missing_figures(results) == []
    for figure in FIGURES:
        value = lookup(results, figure)
        assert isinstance(value, (int, float)) and math.isfinite(value), figure
    assert results["meta"]["mode"] == "quick"
    assert results["memory"]["soak_steps"] == 500
    memory = results["memory"]  # the vector env's bytes an env, from a child of each size (a finite figure
    # above: at the quick sizes, 150 envs' 0.8 MB, the RSS difference is within the allocator's noise and
    # read -1447 bytes an env in one run; the full sizes measure it)
    assert memory["vector_num_envs"] == [TINY.memory_small_num_envs, TINY.memory_large_num_envs]
    assert "| PumaTrack / Reacher |" in stdout


def test_quick_mode_reports_every_target_and_the_machine(quick_results):
    results, _ = quick_results
    # Every target of a figure the quick mode makes (it runs one of puma-eval's commands, not all three).
    assert [t["target"] for t in results["targets"]] == [t.name for t in TARGETS if t.figure in FIGURES]
    assert all(isinstance(t["met"], bool) for t in results["targets"])
    machine = results["meta"]["machine"]
    assert machine["nproc"] >= 1 and machine["cpu_model"]
    for package in ("python", "mujoco", "gymnasium", "numpy", "torch"):
        assert machine[package]


def test_replays_reproduce_the_timed_physics(quick_results):
    # The overhead figures compare the env with a replay of its own physics; the replay must be exact.
    results, _ = quick_results
    assert results["env_step"]["replay_exact"] is True
    assert results["env_step"]["env_flags_exact"] is True  # the env's skipped stages change no number
    assert all(results["closed_loop"][c]["replay_exact"] is True for c in ("osc", "spline_pd"))
    assert results["vector"]["python_only_exact"] is True  # the vector env with its physics taken out
    assert results["vector"]["python_after_pause_exact"] is True  # the same, sleeping in each step
    assert results["vector"]["osc_closed_loop"]["python_only_exact"] is True


@pytest.mark.parametrize("pause", [0.0, 0.002])
def test_plant_replay_runs_the_env_without_its_physics(pause):
    import gymnasium as gym
    import numpy as np

    import puma_env
    from benchmarks.timing import PlantReplay

    env = gym.make(puma_env.ENV_ID)
    actions = np.random.default_rng(3).uniform(-1.0, 1.0, (80, 3))  # episodes end on the error bound
    observations: list[np.ndarray] = []

    def block() -> float:
        observations.append(env.reset(seed=7)[0])
        for a in actions:
            obs, _, terminated, truncated, _ = env.step(a)
            observations.append(obs)
            if terminated or truncated:
                observations.append(env.reset()[0])
        return 0.0

    plants = env.unwrapped.core.plants
    replay = PlantReplay(plants, block, pause=pause)  # records one run, with physics and no pause
    recorded = observations.copy()
    assert len(recorded) > len(actions) + 1  # the run reset at least once inside the block

    def no_physics(*args, **kwargs):
        raise AssertionError("the replay called MuJoCo")

    plants._pool.rollout = no_physics
    observations.clear()
    replay()
    assert replay.exact is True
    np.testing.assert_array_equal(np.array(observations), np.array(recorded))
    assert len(replay.pauses) == 1 and replay.pauses[0] >= len(actions) * pause  # slept in each step
    assert (replay.pauses[0] == 0.0) == (pause == 0.0)  # no pause asked: none slept


def test_plant_replay_rejects_a_negative_pause():
    import gymnasium as gym

    import puma_env
    from benchmarks.timing import PlantReplay

    env = gym.make(puma_env.ENV_ID)
    with pytest.raises(ValueError, match=r"pause must be >= 0 seconds, got -0\.001"):
        PlantReplay(env.unwrapped.core.plants, lambda: 0.0, pause=-0.001)


def test_the_closed_loop_alone_completes_every_episode(monkeypatch):
    # RESULTS.md's before/after comparison runs this function at two commits.
    from benchmarks.vector import _closed_loop

    on_the_short_path(monkeypatch)
    out = _closed_loop(TINY, 2)
    assert out["completed"] is True and out["num_envs"] == 2
    assert math.isfinite(out["real_time_factor"]) and out["real_time_factor"] > 0


def test_quick_mode_closed_loop_completes_in_the_interleaved_rounds(quick_results):
    results, _ = quick_results
    closed_loop = results["vector"]["osc_closed_loop"]
    assert closed_loop["completed"] is True and closed_loop["num_envs"] == TINY.closed_loop_num_envs


def test_quick_mode_closed_loop_has_the_ceiling_of_its_own_n(quick_results):
    vector = quick_results[0]["vector"]
    assert vector["num_envs"] != vector["osc_closed_loop"]["num_envs"]
    assert vector["osc_closed_loop"]["ceiling_real_time_factor"] != vector["ceiling_real_time_factor"]


def test_quick_mode_sac_ratio_is_the_median_of_paired_rounds(quick_results):
    training = quick_results[0]["training"]
    ratios = training["ratio_pumatrack_over_reacher_rounds"]
    assert training["rounds"] == TINY.sac_rounds == len(ratios)
    assert training["ratio_pumatrack_over_reacher"] == statistics.median(ratios)
    assert training["ratio_pumatrack_over_reacher_range"] == [min(ratios), max(ratios)]


def test_envpool_ceiling_is_measured_like_ours():
    # Reacher-v5's plants through one Rollout on every core, one chunk per thread, as our ceiling.
    from benchmarks.vector import _reacher_rollout_block
    from puma_env.batch import machine_cores

    block, pool = _reacher_rollout_block(TINY, 4)
    try:
        assert block() > 0.0 and block() > 0.0
        assert pool.nthread == machine_cores()
    finally:
        pool.close()


def usage_error(main, argv: list[str], capsys) -> str:
    """What ``main(argv)`` prints on stderr when it exits with argparse's usage error (2)."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    return capsys.readouterr().err


def test_bad_soak_steps_is_a_usage_error(capsys):
    from benchmarks.__main__ import main

    assert "--soak-steps must be a whole number >= 1, got 0" in usage_error(main, ["--soak-steps", "0"], capsys)


@pytest.mark.parametrize(
    ("changes", "message"),
    [({"repeats": 0}, "repeats must be a whole number >= 1, got 0"),
     ({"sac_learning_starts": 300}, "sac_learning_starts must be below sac_total_steps (200), got 300"),
     ({"batch_num_envs": 0}, "batch_num_envs must be a whole number >= 1, got 0"),
     ({"soak_samples": 1}, "soak_samples must be a whole number >= 2 (start and end), got 1")],
)  # fmt: skip
def test_config_validation(changes, message):
    fields = {**vars(QUICK), **changes}
    with pytest.raises(ValueError, match=exactly(message)):
        BenchConfig(**fields)


def test_write_json_replaces_atomically(tmp_path):
    path = tmp_path / "out" / "r.json"
    write_json(path, {"a": 1})
    write_json(path, {"a": 2})
    assert json.loads(path.read_text()) == {"a": 2}
    assert [p.name for p in path.parent.iterdir()] == ["r.json"]


@pytest.fixture
def scratch_repo(tmp_path) -> Path:
    """A git repository of one commit holding this checkout's code. python_cost adds and removes
    worktrees of the repository its own file is in: run against the checkout, two runs at once would
    clash, and a checkout without git could not run it."""
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    repo = tmp_path / "repo"
    for folder in ("benchmarks", "puma_env", "controllers", "train", "configs"):
        shutil.copytree(REPO / folder, repo / folder, symlinks=True, ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "GIT_CONFIG_GLOBAL": os.devnull, "GIT_CONFIG_NOSYSTEM": "1"}
    identity = ["-c", "user.name=test", "-c", "user.email=test@example.invalid"]
    for cmd in (["init", "-q"], ["add", "-A"], [*identity, "commit", "-q", "-m", "the code under test"]):
        subprocess.run(["git", *cmd], cwd=repo, env=env, check=True, capture_output=True)
    return repo


def test_python_cost_compares_revisions_in_alternating_processes(scratch_repo):
    cmd = [sys.executable, "-m", "benchmarks.python_cost", "--revisions", "HEAD", "HEAD~0", "--rounds", "1"]
    cmd += ["--vector-steps", "5", "--single-steps", "20", "--repeats", "1"]
    env = {**os.environ, "PYTHONPATH": str(scratch_repo)}
    out = subprocess.run(cmd, cwd=scratch_repo, env=env, capture_output=True, text=True, timeout=300, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    runs = [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]  # one line per process
    assert [run["revision"] for run in runs] == ["HEAD", "HEAD~0"]
    for run in runs:
        for key in ("vector_python_only_us_per_step", "single_python_only_us_per_step", "sb3_python_only_us_per_step"):
            assert math.isfinite(run[key]) and run[key] > 0
    assert "HEAD~0 / HEAD: median" in out.stdout  # the paired ratios
    worktrees = subprocess.run(["git", "worktree", "list"], cwd=scratch_repo, capture_output=True, text=True).stdout
    assert worktrees.count("\n") == 1, worktrees  # the repository alone: both removed again


def test_eval_revisions_times_puma_eval_at_each_revision_in_turn(tmp_path, monkeypatch, capsys):
    # The worktrees are benchmarks.revisions' (python_cost's test runs them on a scratch repository);
    # here: which code each run gets, in which order, and what is printed of the times.
    import contextlib

    from benchmarks import eval_revisions

    trees = [tmp_path / "rev0", tmp_path / "rev1"]

    @contextlib.contextmanager
    def worktrees(revisions, prefix):
        assert list(revisions) == ["OLD", "NEW"]
        yield tmp_path, trees

    seconds = iter([10.0, 8.0, 12.0, 9.0, 11.0, 8.8])
    calls = []

    def run_seconds(args, environ=None):
        calls.append((list(args), environ))
        return next(seconds)

    monkeypatch.setattr(eval_revisions, "worktrees", worktrees)
    monkeypatch.setattr(eval_revisions, "run_seconds", run_seconds)
    monkeypatch.setattr(eval_revisions, "comparison_problem", lambda revisions, rounds: None)
    args = ["--controllers", "osc", "--scenarios", "nominal", "--no-figures"]
    assert eval_revisions.main(["--revisions", "OLD", "NEW", "--rounds", "3", f"--args={' '.join(args)}"]) == 0
    assert calls == [(args, {"PYTHONPATH": str(tree)}) for _ in range(3) for tree in trees]  # alternating
    out = capsys.readouterr().out.splitlines()
    rounds = [" ".join(line.split()) for line in out[1:4]]
    assert rounds == ["round 1/3 OLD 10.0 s", "round 1/3 NEW 8.0 s", "round 2/3 OLD 12.0 s"]
    assert out[-3:] == [
        "         OLD: median   11.0 s  (10.0, 12.0, 11.0)",
        "         NEW: median    8.8 s  (8.0, 9.0, 8.8)",
        "NEW / OLD: median 0.800 (0.750-0.800)",
    ]


@pytest.mark.parametrize(
    ("args", "message"),
    [(["--revisions", "HEAD"], "--revisions needs at least two revisions, got ['HEAD']"),
     (["--revisions", "HEAD", "HEAD", "--rounds", "0"], "--rounds must be a whole number >= 1, got 0"),
     (["--repeats", "0"], "repeats must be a whole number >= 1, got 0")],
)  # fmt: skip
def test_python_cost_usage_errors(args, message, capsys):
    from benchmarks.python_cost import main

    assert message in usage_error(main, args, capsys)  # refused before any git command or measurement


def test_the_cores_benchmark_times_one_process_against_several(capsys):
    from benchmarks import cores

    result = cores.measure(work=20_000, rounds=2, processes=2)
    assert len(result["alone_s"]) == len(result["together_s"]) == 2
    assert all(s > 0 for s in result["alone_s"] + result["together_s"])
    low, high = result["speedup_range"]
    assert 0 < low <= result["speedup"] <= high
    with pytest.raises(ValueError, match=r"processes must be a whole number >= 1, got 0"):
        cores.measure(work=10, rounds=1, processes=0)
    cores.main(["--work", "20000", "--rounds", "1", "--processes", "1"])
    assert capsys.readouterr().out.startswith("1 process at once do ")


def test_the_machines_cores_without_an_affinity_mask_are_all_of_them(monkeypatch):
    # macOS and Windows have no os.sched_getaffinity: every core the machine has.
    import os

    from puma_env.batch import machine_cores

    assert machine_cores() == len(os.sched_getaffinity(0))
    monkeypatch.delattr(os, "sched_getaffinity")
    monkeypatch.setattr(os, "cpu_count", lambda: 6)
    assert machine_cores() == 6
