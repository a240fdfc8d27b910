"""``benchmarks/RESULTS.md`` quotes the result files it names: its tables of ``results.json``, ``results-mpc.json``
and ``results-eval.json`` are those files' numbers, as printed to the digits shown."""

from __future__ import annotations

import json
import statistics
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
RESULTS_MD = (BENCH / "RESULTS.md").read_text(encoding="utf-8")


def table_rows(header: str) -> dict[str, list[str]]:
    """The rows of the Markdown table whose header line starts with ``header``: first cell -> the rest."""
    lines = RESULTS_MD.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    rows = {}
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0]] = cells[1:]
    return rows


def test_the_mpc_call_table_is_results_mpc_json():
    results = json.loads((BENCH / "results-mpc.json").read_text(encoding="utf-8"))
    keys = ("median_ms", "p99_ms", "max_ms", "cpu_median_ms", "cpu_p99_ms")
    rows = table_rows("| controller | median [ms] | p99 [ms] |")
    assert set(rows) == {"`mpc`", "`osc_observer`"}
    for name, cells in rows.items():
        figures = results[name.strip("`")]
        assert cells == [*(f"{figures[k]:.2f}" for k in keys), str(figures["fallbacks"])], name


def test_the_eval_timing_table_is_results_eval_json():
    results = json.loads((BENCH / "results-eval.json").read_text(encoding="utf-8"))["eval"]
    rows = table_rows("| run | three rounds [s] | median [s] |")
    commands = {
        "`puma-eval` (figures included)": "default",
        "`puma-eval --no-figures`": "no_figures",
        "`puma-eval --controllers osc --scenarios nominal`": "osc_nominal",
    }
    assert set(rows) == set(commands)
    for label, key in commands.items():
        run = results[key]
        assert run["seconds"] == statistics.median(run["runs_s"])
        rounds, median, ceiling, ratio = rows[label][:4]
        assert rounds == ", ".join(f"{s:.1f}" for s in run["runs_s"]), label
        ratio_shown = f"{run['over_ceiling']:.2f}" if run["over_ceiling"] < 10 else f"{run['over_ceiling']:.1f}"
        assert [median, ceiling, ratio] == [f"{run['seconds']:.1f}", f"{run['ceiling_s']:.2f}", ratio_shown], label


def test_the_last_full_runs_table_is_results_json_as_the_benchmark_prints_it():
    from benchmarks.report import table

    printed = table(json.loads((BENCH / "results.json").read_text(encoding="utf-8"))).splitlines()
    quoted = set(RESULTS_MD.splitlines())
    assert [line for line in printed if line not in quoted] == []


def test_the_idle_batch_and_sac_runs_are_quoted_from_their_files():
    text = " ".join(RESULTS_MD.split())
    vector = json.loads((BENCH / "results-vector.json").read_text(encoding="utf-8"))["vector"]
    assert (
        f"vector env / its rollout ceiling {vector['vector_over_ceiling']:.3f}, EnvPool Reacher-v5 / its rollout "
        f"ceiling {vector['envpool_over_ceiling']:.3f}, EnvPool / the older ceiling "
        f"{vector['envpool_over_cores_mj_step']:.3f}, the OSC closed loop / the ceiling of its own 64 envs "
        f"{vector['osc_closed_loop']['over_ceiling']:.3f}; the threads' speed-ups "
        f"{vector['ceiling_thread_speedup']:.2f} x (ours) and {vector['envpool_ceiling_thread_speedup']:.2f} x "
        "(Reacher's rollout)"
    ) in text
    training = json.loads((BENCH / "results-training.json").read_text(encoding="utf-8"))["training"]
    low, high = training["ratio_pumatrack_over_reacher_range"]
    assert f"SAC PumaTrack / Reacher {training['ratio_pumatrack_over_reacher']:.3f}, the median of 7" in text
    assert f"the rounds ranging {low:.3f}-{high:.3f}" in text
    assert f"the learner alone {training['gradient_ratio_pumatrack_over_reacher']:.3f}" in text
