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
