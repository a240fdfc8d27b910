"""The benchmark entry point: its quick mode produces every figure and valid JSON (never a speed)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

# benchmarks/ is a tool of the repository, not an installed package: pytest's pythonpath = ["."]
from benchmarks.config import QUICK, BenchConfig
from benchmarks.report import FIGURES, TARGETS, lookup, missing_figures, write_json

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def quick_results(tmp_path_factory) -> tuple[dict, str]:
    path = tmp_path_factory.mktemp("bench") / "results.json"
    out = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--quick", "--soak-steps", "500", "--json", str(path)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert not list(path.parent.glob(".*.tmp")), "the atomic write left its temp file behind"
    return json.loads(path.read_text()), out.stdout


def test_quick_mode_produces_every_figure(quick_results):
    results, stdout = quick_results
    assert missing_figures(results) == []
    for figure in FIGURES:
        value = lookup(results, figure)
        assert isinstance(value, (int, float)) and math.isfinite(value), figure
    assert results["meta"]["mode"] == "quick"
    assert results["memory"]["soak_steps"] == 500
    assert "| PumaTrack / Reacher |" in stdout


def test_quick_mode_reports_every_target_and_the_machine(quick_results):
    results, _ = quick_results
    assert [t["target"] for t in results["targets"]] == [t.name for t in TARGETS]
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


def test_the_closed_loop_alone_completes_every_episode():
    # RESULTS.md's before/after comparison runs this function at two commits.
    from benchmarks.vector import _closed_loop

    out = _closed_loop(QUICK, 2)
    assert out["completed"] is True and out["num_envs"] == 2
    assert math.isfinite(out["real_time_factor"]) and out["real_time_factor"] > 0


def test_quick_mode_closed_loop_completes_in_the_interleaved_rounds(quick_results):
    results, _ = quick_results
    closed_loop = results["vector"]["osc_closed_loop"]
    assert closed_loop["completed"] is True and closed_loop["num_envs"] == QUICK.closed_loop_num_envs


def test_bad_soak_steps_is_a_usage_error():
    out = subprocess.run(
        [sys.executable, "-m", "benchmarks", "--soak-steps", "0"], cwd=REPO, capture_output=True, text=True, check=False
    )
    assert out.returncode == 2 and "--soak-steps must be a whole number >= 1, got 0" in out.stderr


@pytest.mark.parametrize(
    ("changes", "message"),
    [({"repeats": 0}, "repeats must be a whole number >= 1, got 0"),
     ({"sac_learning_starts": 300}, "sac_learning_starts must be below sac_total_steps"),
     ({"batch_num_envs": 0}, "batch_num_envs must be a whole number >= 1, got 0"),
     ({"soak_samples": 1}, "soak_samples must be >= 2")],
)  # fmt: skip
def test_config_validation(changes, message):
    fields = {**vars(QUICK), **changes}
    with pytest.raises(ValueError, match=message):
        BenchConfig(**fields)


def test_write_json_replaces_atomically(tmp_path):
    path = tmp_path / "out" / "r.json"
    write_json(path, {"a": 1})
    write_json(path, {"a": 2})
    assert json.loads(path.read_text()) == {"a": 2}
    assert [p.name for p in path.parent.iterdir()] == ["r.json"]


def test_python_cost_compares_revisions_in_alternating_processes():
    from benchmarks.python_cost import CostConfig, compare

    tiny = CostConfig(vector_steps=5, single_steps=20, repeats=1)
    runs = compare(["HEAD", "HEAD~0"], rounds=1, cfg=tiny)
    assert [run["revision"] for run in runs] == ["HEAD", "HEAD~0"]
    for run in runs:
        for key in ("vector_python_only_us_per_step", "single_python_only_us_per_step", "sb3_python_only_us_per_step"):
            assert math.isfinite(run[key]) and run[key] > 0
    worktrees = subprocess.run(["git", "worktree", "list"], cwd=REPO, capture_output=True, text=True, check=True)
    assert "python-cost-" not in worktrees.stdout  # removed again


@pytest.mark.parametrize(
    ("args", "message"),
    [(["--revisions", "HEAD"], "--revisions needs at least two revisions, got ['HEAD']"),
     (["--revisions", "HEAD", "HEAD", "--rounds", "0"], "--rounds must be >= 1, got 0"),
     (["--repeats", "0"], "repeats must be a whole number >= 1, got 0")],
)  # fmt: skip
def test_python_cost_usage_errors(args, message):
    out = subprocess.run(
        [sys.executable, "-m", "benchmarks.python_cost", *args], cwd=REPO, capture_output=True, text=True, check=False
    )
    assert out.returncode == 2 and message in out.stderr
