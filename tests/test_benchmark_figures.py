"""How the benchmarks turn timed seconds into the figures and verdicts the docs quote: medians of
rounds, ratios, the rotating order of the rounds, each target's met/missed verdict (synthetic
seconds, nothing timed)."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pytest

from benchmarks import evaluation, report
from benchmarks.config import FULL, BenchConfig
from benchmarks.report import TARGETS, Target, evaluate_targets, table
from benchmarks.timing import interleaved, median_rate, median_ratio

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


def test_a_target_is_met_at_its_threshold_and_missed_past_it():
    at_least, at_most = Target("a", "x.y", ">=", 2.0), Target("b", "x.y", "<=", 2.0)
    assert (at_least.met(2.0), at_least.met(1.999), at_least.met(3.0)) == (True, False, True)
    assert (at_most.met(2.0), at_most.met(2.001), at_most.met(1.0)) == (True, False, True)


def test_each_verdict_reads_its_own_figure_against_its_own_threshold():
    results = {
        "vector": {"vector_over_ceiling": 0.9, "vector_over_single": 1.9, "single_over_reacher": 0.7},
        "eval": {"default": {"seconds": 20.0}, "no_figures": {"seconds": 20.0}, "osc_nominal": {"seconds": 4.0}},
    }
    verdicts = {t["figure"]: (t["value"], t["met"]) for t in evaluate_targets(results)}
    assert verdicts == {
        "vector.vector_over_ceiling": (0.9, True),
        "vector.vector_over_single": (1.9, False),
        "vector.single_over_reacher": (0.7, True),
        "eval.default.seconds": (20.0, True),
        "eval.no_figures.seconds": (20.0, False),  # over its 15 s
        "eval.osc_nominal.seconds": (4.0, True),
    }
    assert [t.threshold for t in TARGETS if t.figure.startswith("eval.")] == [30.0, 15.0, 5.0]


def test_the_table_says_missing_for_a_figure_its_section_lacks_and_no_for_a_missed_target():
    results = {"memory": {"soak_rss_change_mb": 2.5}}
    results["targets"] = evaluate_targets(results)
    lines = table(results).splitlines()
    assert "| peak RSS, rollout | missing | MiB |" in lines
    assert "| soak RSS change | +2.50 | MiB |" in lines
    assert lines[-1] == "| soak RSS change <= 1 MiB | 2.5 | NO |"
    assert not [line for line in lines if "mj_step" in line]  # the sections that did not run have no row


def test_a_quick_runs_table_leaves_out_what_it_does_not_time_and_judges_no_target():
    results = {
        "meta": {"mode": "quick"},
        "eval": {"osc_nominal": {"seconds": 4.0, "ceiling_s": 1.0, "over_ceiling": 4.0}},
    }
    results["targets"] = evaluate_targets(results)
    lines = table(results).splitlines()
    assert not [line for line in lines if "missing" in line]  # before: the default run's rows, 'missing'
    assert "| target | value at the quick sizes | met |" in lines
    assert lines[-1] == "| puma-eval --controllers osc --scenarios nominal <= 5 s | 4 | not judged (quick sizes) |"


def test_each_row_of_the_table_shows_its_own_figure():
    """Every figure a value of its own (1.25, 2.25, ...; a range a pair): a row reading another
    row's path shows the other's value."""
    results: dict = {}
    expected = []
    for k, (label, path, unit, fmt) in enumerate(report._ROWS):
        *sections, key = path.split(".")
        node = results
        for section in sections:
            node = node.setdefault(section, {})
        value = (k + 1.25, k + 1.5) if "[1]" in fmt else k + 1 if fmt == "{:d}" else k + 1.25  # a range is a pair
        node[key] = value
        expected.append(f"| {label} | {fmt.format(value)} | {unit} |")
    lines = table(results).splitlines()
    assert lines[2 : 2 + len(expected)] == expected


def test_rates_and_ratios_are_medians_over_rounds():
    assert median_rate(100, [1.0, 2.0, 10.0]) == 50.0  # not 100 / the mean
    # the median of the per-round ratios (2, 3, 1), not the ratio of the medians (6 / 2)
    assert median_ratio([2.0, 6.0, 9.0], [1.0, 2.0, 9.0]) == 2.0


def test_rounds_rotate_which_block_runs_first():
    calls: list[str] = []
    seconds = itertools.count(1.0)

    def block(name: str):
        return lambda: calls.append(name) or next(seconds)

    timed = interleaved({name: block(name) for name in "abc"}, repeats=4)
    assert "".join(calls) == "abc" + "bca" + "cab" + "abc"
    assert timed == {"a": [1.0, 6.0, 8.0, 10.0], "b": [2.0, 4.0, 9.0, 11.0], "c": [3.0, 5.0, 7.0, 12.0]}


def test_each_eval_command_is_the_median_of_its_rounds_over_its_physics_ceiling(monkeypatch):
    runs = iter([3.0, 30.0, 300.0, 1.0, 10.0, 100.0, 8.0, 80.0, 800.0])  # round by round, command by command
    monkeypatch.setattr(evaluation, "run_seconds", lambda args: next(runs))
    monkeypatch.setattr(evaluation, "ceiling_seconds", lambda args: 2.0)
    out = evaluation.evaluation(BenchConfig(eval_repeats=3))
    assert list(out) == ["default", "no_figures", "osc_nominal"]
    assert out["default"] == {"seconds": 3.0, "runs_s": [3.0, 1.0, 8.0], "ceiling_s": 2.0, "over_ceiling": 1.5}
    assert out["osc_nominal"]["seconds"] == 300.0 and out["osc_nominal"]["over_ceiling"] == 150.0


def test_the_shipped_results_were_measured_with_the_full_runs_rounds():
    eval_runs = json.loads((BENCH / "results-eval.json").read_text(encoding="utf-8"))["eval"]
    assert {name: len(run["runs_s"]) for name, run in eval_runs.items()} == dict.fromkeys(eval_runs, FULL.eval_repeats)
    training = json.loads((BENCH / "results-training.json").read_text(encoding="utf-8"))["training"]
    assert training["rounds"] == len(training["ratio_pumatrack_over_reacher_rounds"]) == FULL.sac_rounds


def test_the_cores_speedup_is_the_median_of_p_times_alone_over_together():
    from benchmarks import cores

    result = cores.measure(work=20_000, rounds=3, processes=2)
    speedups = sorted(2 * a / t for a, t in zip(result["alone_s"], result["together_s"], strict=True))
    assert result["speedup"] == speedups[1] and result["speedup_range"] == [speedups[0], speedups[-1]]


@pytest.mark.parametrize("steps", [499, 500])
def test_sac_must_learn_for_at_least_one_step(steps):
    with pytest.raises(ValueError, match="sac_learning_starts must be below sac_total_steps"):
        BenchConfig(sac_total_steps=steps, sac_learning_starts=500)


def test_the_env_share_of_sac_is_its_learning_rate_times_the_envs_step_time(monkeypatch):
    import io

    import benchmarks.__main__ as entry
    import benchmarks.physics as physics
    import benchmarks.training as training

    monkeypatch.setattr(physics, "env_step", lambda cfg: {"pumatrack_us_per_step": 100.0, "reacher_us_per_step": 50.0})
    learning = {"pumatrack_learning_steps_per_s": 2000.0, "reacher_learning_steps_per_s": 1000.0}
    monkeypatch.setattr(training, "training", lambda cfg: dict(learning))
    results = entry.run(FULL, "full", log=io.StringIO(), only=("env_step", "training"))
    shares = (results["training"]["pumatrack_env_share"], results["training"]["reacher_env_share"])
    assert shares == pytest.approx((0.2, 0.05))


def test_missing_figures_are_those_of_the_sections_that_ran_and_the_full_runs_eval_commands():
    from benchmarks.report import EVAL_FULL_FIGURES, missing_figures

    eval_quick = {"osc_nominal": {"seconds": 4.0, "ceiling_s": 1.0, "over_ceiling": 4.0}}
    assert missing_figures({"meta": {"mode": "quick"}, "eval": eval_quick}) == []
    assert missing_figures({"meta": {"mode": "full"}, "eval": eval_quick}) == list(EVAL_FULL_FIGURES)
    flag = {**eval_quick, "osc_nominal": {**eval_quick["osc_nominal"], "ceiling_s": True}}
    assert missing_figures({"eval": flag}) == ["eval.osc_nominal.ceiling_s"]  # a flag is not a figure


def test_the_cores_speedup_times_the_slowest_of_the_blocks_at_once(monkeypatch):
    from benchmarks import cores

    class InTurn:  # the pool's calls in this process, in order
        def __init__(self, processes):
            pass

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def map(self, fn, args, chunksize=None):
            return [fn(a) for a in args]

        def apply(self, fn, args):
            return fn(*args)

    seconds = iter([0.1, 0.1, 1.0, 1.0, 4.0])  # the warm-up; then alone 1 s, at once 1 s and 4 s
    monkeypatch.setattr(cores.multiprocessing, "get_context", lambda method: type("Context", (), {"Pool": InTurn}))
    monkeypatch.setattr(cores, "block", lambda work: next(seconds))
    result = cores.measure(work=10, rounds=1, processes=2)
    assert result["together_s"] == [4.0] and result["speedup"] == 0.5
