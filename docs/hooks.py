"""MkDocs hooks: the numbers and tables of the pages, read at build time from the files that
commands regenerate, so no number in the site is typed by hand.

A page writes a directive ``{{ NAME ARG ... }}``; ``on_page_markdown`` replaces it:

| directive | replaced by |
|-----------|-------------|
| ``{{ results_table [SOURCE] }}`` | ``train.studies.results_table`` of ``docs/results/scorecard.json`` (or SOURCE's) |
| ``{{ scorecard CONTROLLER SCENARIO KEY [FORMAT] }}`` | a record's value in ``docs/results/scorecard.json`` |
| ``{{ pumasim CONTROLLER SCENARIO KEY [FORMAT] }}`` | the same in ``docs/results/pumasim/scorecard.json`` |
| ``{{ tracker CONTROLLER SCENARIO KEY [FORMAT] }}`` | the same in ``docs/results/pumasim_tracker/scorecard.json`` |
| ``{{ identified CONTROLLER SCENARIO KEY [FORMAT] }}`` | the same in ``docs/results/identified/scorecard.json`` |
| ``{{ seeds CONTROLLER SCENARIO KEY [FORMAT] }}`` | the same in ``docs/results/seeds/seed_report.json`` |
| ``{{ mpc CONTROLLER SCENARIO KEY [FORMAT] }}`` | the same in ``docs/results/mpc/scorecard.json`` |
| ``{{ mpc_call DOTTED.KEY [FORMAT] }}`` | a figure of ``benchmarks/results-mpc.json`` |
| ``{{ ratio SOURCE C1 S1 C2 S2 KEY [FORMAT] }}`` | the value of C1 on S1 over that of C2 on S2 |
| ``{{ bench DOTTED.KEY [FORMAT] }}`` | a figure of ``benchmarks/results.json`` (a list's item by its index) |
| ``{{ bench_table SECTION }}`` | the Speed page's table of that section of ``benchmarks/results.json`` |
| ``{{ bench_targets }}`` | the targets of ``benchmarks/results.json`` (``puma-eval``'s: the later file's) |
| ``{{ eval_timing }}`` | ``benchmarks/results-eval.json``'s table when it exists, else how to make it |
| ``{{ policy FOLDER FIELD }}`` | a training figure of ``policies/FOLDER/eval.csv`` (``policy_field``) |
| ``{{ help PROGRAM }}`` | the ``--help`` of ``puma-eval``, ``puma-train`` or a ``python -m`` module |

FORMAT is a Python format spec (default ``.3f``). A directive naming a missing record or key stops
the build (``mkdocs build --strict``) with the page and the directive.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import runpy
import shlex
import sys
import warnings
from functools import cache
from pathlib import Path
from typing import Any
from unittest import mock

ROOT = Path(__file__).resolve().parents[1]
SOURCES = {
    "scorecard": ROOT / "docs" / "results" / "scorecard.json",
    "pumasim": ROOT / "docs" / "results" / "pumasim" / "scorecard.json",
    "tracker": ROOT / "docs" / "results" / "pumasim_tracker" / "scorecard.json",
    "identified": ROOT / "docs" / "results" / "identified" / "scorecard.json",
    "seeds": ROOT / "docs" / "results" / "seeds" / "seed_report.json",
    "mpc": ROOT / "docs" / "results" / "mpc" / "scorecard.json",
}
BENCH = ROOT / "benchmarks" / "results.json"
EVAL_BENCH = ROOT / "benchmarks" / "results-eval.json"
MPC_BENCH = ROOT / "benchmarks" / "results-mpc.json"
DIRECTIVE = re.compile(r"\{\{\s*([a-z_]+)((?:\s+[^\s}]+)*)\s*\}\}")
PROGRAMS = {"puma-eval": "train.evaluation", "puma-train": "train"}

# The Speed page's tables: (figure key in its section, label, what the ratio or rate means, format).
BENCH_ROWS: dict[str, tuple[tuple[str, str, str, str], ...]] = {
    "vector": (
        ("vector_steps_per_s", "vector env, 64 envs", "env steps per second of `PumaTrackVectorEnv`", ",.0f"),
        (
            "ceiling_steps_per_s",
            "its physics ceiling",
            "`mujoco.rollout` alone on the same 64 plants and threads",
            ",.0f",
        ),
        (
            "vector_over_ceiling",
            "vector env / ceiling",
            "the share of the bare physics rate the env keeps (1 = free)",
            ".3f",
        ),
        ("vector_over_single", "vector env / single env", "what batching buys over stepping one env", ".2f"),
        (
            "single_over_reacher",
            "single env / Reacher-v5",
            "one `PumaTrack-v0` against Gymnasium's MuJoCo reacher",
            ".3f",
        ),
        (
            "vector_rollout_over_ceiling_time",
            "its rollout calls / the ceiling's",
            "1: the env does not slow the physics",
            ".2f",
        ),
        (
            "vector_python_over_python_only",
            "its Python between physics calls / alone",
            "the env's Python time per step next to the physics over alone (> 1: slower)",
            ".2f",
        ),
        (
            "vector_over_ceiling_python_only",
            "vector env / ceiling, Python as fast as alone",
            "the ratio with the env's Python timed alone",
            ".3f",
        ),
        (
            "vector_python_after_pause_over_python_only",
            "its Python after a sleep / alone",
            "the same after a plain wait, no physics (> 1: slower)",
            ".2f",
        ),
        ("ceiling_thread_speedup", "ceiling on 2 threads / on 1", "the rollout threads' speed-up", ".2f"),
        ("ceiling_real_time_factor", "ceiling, simulated time / wall time", "x real time for 64 arms", ".0f"),
    ),
    "closed_loop_64": (
        (
            "real_time_factor",
            "OSC closed loop, 64 seeds of C4",
            "simulated seconds per wall second, over all 64 arms",
            ".0f",
        ),
        (
            "ceiling_real_time_factor",
            "the ceiling of its 64 envs",
            "x real time, `mujoco.rollout` alone on the loop's own plants, in the same rounds",
            ".0f",
        ),
        (
            "over_ceiling",
            "its real-time factor / the ceiling's",
            "the share of the bare physics the closed loop keeps",
            ".3f",
        ),
        ("python_only_real_time_factor", "the OSC and the env alone", "x real time with the physics taken out", ".0f"),
        (
            "over_ceiling_python_as_alone",
            "closed loop / ceiling, Python as fast as alone",
            "the ratio with the Python timed alone",
            ".3f",
        ),
    ),
    "env_step": (
        ("pumatrack_steps_per_s", "single env `env.step` (gym.make)", "steps per second", ",.0f"),
        ("reacher_steps_per_s", "Reacher-v5 `env.step` (gym.make)", "steps per second", ",.0f"),
        ("pumatrack_us_per_step", "single env step", "µs per step", ".1f"),
        ("pumatrack_rollout_us_per_step", "of which its physics (`mujoco.rollout`, N = 1)", "µs per step", ".1f"),
        ("pumatrack_python_only_us_per_step", "the env's Python alone", "µs per step, physics taken out", ".1f"),
        (
            "ratio_rollout_only_over_reacher",
            "single env / Reacher-v5 if the step were its physics only",
            "the best any env code could give",
            ".3f",
        ),
        (
            "ratio_python_only_over_reacher",
            "single env / Reacher-v5 with no physics at all",
            "the best any physics could give",
            ".3f",
        ),
    ),
    "training": (
        ("pumatrack_learning_steps_per_s", "SAC on PumaTrack-v0 (learning)", "env steps per second", ".1f"),
        ("reacher_learning_steps_per_s", "SAC on Reacher-v5 (learning)", "env steps per second", ".1f"),
        (
            "ratio_pumatrack_over_reacher",
            "SAC PumaTrack / Reacher",
            "1: the env costs SAC nothing more than Reacher",
            ".3f",
        ),
        ("pumatrack_env_share", "env share of SAC's time", "the fraction of a SAC step spent in `env.step`", ".1%"),
    ),
    "envpool": (
        ("envpool_steps_per_s", "EnvPool Reacher-v5, 64 envs", "env steps per second", ",.0f"),
        (
            "envpool_ceiling_steps_per_s",
            "its physics ceiling",
            "`mujoco.rollout` alone on 64 Reacher-v5 plants, threads = cores: our ceiling's yardstick",
            ",.0f",
        ),
        ("envpool_over_ceiling", "EnvPool / its ceiling", "beside *vector env / ceiling* above", ".3f"),
        ("envpool_ceiling_thread_speedup", "its ceiling's threads' speed-up", "measured, not assumed", ".2f"),
        (
            "envpool_over_cores_mj_step",
            "EnvPool / (cores x mj_step)",
            "the older yardstick, which counts every core as a whole single-thread `mj_step`",
            ".3f",
        ),
    ),
    "memory": (
        (
            "soak_rss_change_mb",
            "RSS change over the soak",
            "MiB after the {soak_steps:,}-step soak of the single env",
            "+.2f",
        ),
    ),
}


@cache
def _json(path: Path) -> Any:
    return json.loads(path.read_text(encoding="utf-8"))


def _record(source: str, controller: str, scenario: str) -> dict[str, Any]:
    rows = [r for r in _json(SOURCES[source]) if r["controller"] == controller and r["scenario"] == scenario]
    if not rows:
        raise KeyError(f"no record of {controller!r} on {scenario!r} in {SOURCES[source].relative_to(ROOT)}")
    return rows[0]


def _value(source: str, controller: str, scenario: str, key: str) -> float:
    from train.studies.results_table import mean_value

    _record(source, controller, scenario)
    return mean_value(_json(SOURCES[source]), controller, scenario, key)


def _bench(dotted: str, data: Any = None) -> Any:
    value = _json(BENCH) if data is None else data
    for part in dotted.split("."):
        value = value[int(part)] if isinstance(value, list) else value[part]
    return value


def _bench_section(section: str) -> dict[str, Any]:
    if section == "closed_loop_64":
        return _bench("vector.osc_closed_loop")
    if section == "envpool":
        return _bench("vector")
    return _bench(section)


def bench_table(section: str) -> str:
    values = _bench_section(section)
    if section == "envpool" and not values["envpool_installed"]:
        return 'EnvPool was not installed for the last run (`pip install ".[bench]"` adds it).'
    lines = ["| figure | last run | what it means |", "|---|---:|---|"]
    for key, label, meaning, fmt in BENCH_ROWS[section]:
        lines.append(f"| {label} | {format(values[key], fmt)} | {meaning.format(**values)} |")
    return "\n".join(lines)


def _latest_eval() -> dict[str, Any] | None:
    """The later of ``benchmarks/results-eval.json`` (``python -m benchmarks --only eval`` writes it
    alone) and ``benchmarks/results.json`` (None when neither exists): ``eval_timing`` and the
    targets table both read ``puma-eval``'s runs from it, so the page shows one measurement."""
    found = [_json(path) for path in (EVAL_BENCH, BENCH) if path.exists()]
    if not found:
        return None
    return max(found, key=lambda data: str(data.get("meta", {}).get("started", "")))


def _latest_targets() -> list[dict[str, Any]]:
    """The targets of ``benchmarks/results.json``, those of ``puma-eval``'s runs (``eval.*``) taken
    from ``_latest_eval``."""
    targets = list(_bench("targets"))
    later = _latest_eval()
    if later is None or later is _json(BENCH):
        return targets
    newer = {t["figure"]: t for t in later.get("targets", []) if t["figure"].startswith("eval.")}
    return [newer.get(t["figure"], t) for t in targets]


def bench_targets() -> str:
    lines = ["| target | last run | met |", "|---|---:|---|"]
    for target in _latest_targets():
        value = target["value"]
        shown = f"{value:.3g}" if abs(value) < 100 else f"{value:.0f}"
        lines.append(f"| {target['target']} | {shown} | {'yes' if target['met'] else 'no'} |")
    return "\n".join(lines)


def eval_timing() -> str:
    latest = _latest_eval()
    if latest is None or "eval" not in latest:
        return (
            '!!! note "Not measured in this checkout"\n    `benchmarks/results-eval.json` is not there yet: '
            "`python -m benchmarks --only eval` measures the three runs below on your machine and writes it; "
            "the next build of the site shows its table here."
        )
    data = latest["eval"]
    lines = ["| run | wall time [s] | its physics alone [s] | wall / physics |", "|---|---:|---:|---:|"]
    commands = {"default": "puma-eval", "no_figures": "puma-eval --no-figures"}
    commands["osc_nominal"] = "puma-eval --controllers osc --scenarios nominal"
    for name, row in data.items():
        label = commands.get(name, name)
        lines.append(f"| `{label}` | {row['seconds']:.1f} | {row['ceiling_s']:.2f} | {row['over_ceiling']:.1f} |")
    meta = latest.get("meta", {})
    machine = meta.get("machine", {})
    when = (
        f"Measured {meta.get('started', '?')} on {machine.get('nproc', '?')} cores ({machine.get('cpu_model', '?')})."
    )
    return "\n".join(lines) + "\n\n" + when


def policy_field(folder: str, field: str) -> str:
    """A figure of a shipped policy's training, from its ``eval.csv``: ``kept_steps`` (the env steps of
    the best return, the model kept), ``last_steps`` (of the last evaluation), ``minutes`` (the wall
    time at the last evaluation), ``kept_rms`` (the kept model's validation RMS [mm])."""
    import csv

    with (ROOT / "policies" / folder / "eval.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    kept = max(rows, key=lambda r: float(r["mean_return"]))
    values = {
        "kept_steps": f"{int(kept['timesteps']):,}",
        "last_steps": f"{int(rows[-1]['timesteps']):,}",
        "minutes": f"{float(rows[-1]['wall_s']) / 60:.1f}",
        "kept_rms": f"{float(kept['tracking_rms_mm']):.3f}",
    }
    return values[field]


@cache
def help_text(program: str) -> str:
    """``python -m MODULE --help`` at 80 columns, run in this process (the modules are already
    imported by the build or the tests; a fresh interpreter per program costs a second each)."""
    module = PROGRAMS.get(program, program)
    stdout = io.StringIO()
    # run_module sets argv[0] to the module's file; COLUMNS fixes argparse's wrapping.
    with (
        mock.patch.object(sys, "argv", [module, "--help"]),
        mock.patch.dict(os.environ, {"COLUMNS": "80"}),
        contextlib.redirect_stdout(stdout),
        warnings.catch_warnings(),
    ):
        # A module already imported runs a second time as __main__: harmless for --help.
        warnings.filterwarnings("ignore", "'.*' found in sys.modules", RuntimeWarning)
        try:
            runpy.run_module(module, run_name="__main__", alter_sys=True)
        except SystemExit as stop:
            if stop.code not in (0, None):
                raise RuntimeError(f"{program} --help failed ({stop.code})") from None
    return "```text\n" + stdout.getvalue().rstrip() + "\n```"


def expand(name: str, args: list[str]) -> str:
    """The text of one directive."""
    if name == "results_table":
        from train.studies.results_table import read_records, table

        return table(read_records(SOURCES[args[0] if args else "scorecard"])).rstrip("\n")
    if name in SOURCES:
        controller, scenario, key, *fmt = args
        return format(_value(name, controller, scenario, key), fmt[0] if fmt else ".3f")
    if name == "ratio":
        source, c1, s1, c2, s2, key, *fmt = args
        return format(_value(source, c1, s1, key) / _value(source, c2, s2, key), fmt[0] if fmt else ".2f")
    if name == "bench":
        return format(_bench(args[0]), args[1] if len(args) > 1 else ".3f")  # "s": a string as it is
    if name == "mpc_call":
        return format(_bench(args[0], _json(MPC_BENCH)), args[1] if len(args) > 1 else ".3f")
    if name == "bench_table":
        return bench_table(args[0])
    if name == "bench_targets":
        return bench_targets()
    if name == "eval_timing":
        return eval_timing()
    if name == "policy":
        return policy_field(*args)
    if name == "help":
        return help_text(" ".join(args))
    raise KeyError(f"unknown directive {name!r}")


def render(markdown: str, where: str = "") -> str:
    """``markdown`` with every directive replaced (see the module doc)."""

    def replace(match: re.Match[str]) -> str:
        try:
            return expand(match.group(1), shlex.split(match.group(2)))
        except (KeyError, ValueError, IndexError, RuntimeError, FileNotFoundError) as error:
            raise ValueError(f"{where}: {match.group(0)}: {error}") from error

    return DIRECTIVE.sub(replace, markdown)


def on_page_markdown(markdown: str, page: Any, **kwargs: Any) -> str:
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    return render(markdown, page.file.src_path)
