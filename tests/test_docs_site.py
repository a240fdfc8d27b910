"""The documentation site and the README: every page's directives resolve against the files that
commands regenerate, the README is a short front door whose code blocks are the examples the tests
run, and its results table is the one ``python -m train.studies.results_table`` prints."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from example_files import example_files

from train.studies import results_table

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = ROOT / "README.md"
SCORECARD = DOCS / "results" / "scorecard.json"
PAGES = sorted(p for p in DOCS.rglob("*.md") if "results" not in p.relative_to(DOCS).parts)
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.M | re.S)


def load_hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", DOCS / "hooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def hooks():
    return load_hooks()


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_directive_of_a_page_resolves(page, hooks):
    text = hooks.render(page.read_text(encoding="utf-8"), str(page))
    assert "{{" not in text, re.findall(r"\{\{.*?\}\}", text)


def test_a_directive_naming_no_record_stops_the_build(hooks):
    with pytest.raises(ValueError, match="no record of 'nobody'"):
        hooks.render("{{ scorecard nobody nominal rms_position_error_mm }}", "page.md")
    with pytest.raises(ValueError, match="unknown directive"):
        hooks.render("{{ nothing_known }}", "page.md")


def test_a_directive_reads_the_scorecard(hooks):
    records = json.loads(SCORECARD.read_text())
    (osc,) = [r for r in records if r["controller"] == "osc" and r["scenario"] == "nominal"]
    text = hooks.render("{{ scorecard osc nominal rms_position_error_mm .4f }}", "page.md")
    assert text == f"{osc['rms_position_error_mm']:.4f}"


def test_the_eval_timing_is_shown_when_its_file_exists_and_how_to_make_it_when_not(hooks, tmp_path, monkeypatch):
    monkeypatch.setattr(hooks, "EVAL_BENCH", tmp_path / "results-eval.json")
    monkeypatch.setattr(hooks, "BENCH", tmp_path / "results.json")
    assert "python -m benchmarks --only eval" in hooks.eval_timing()
    run = {"seconds": 2.5, "runs_s": [2.5], "ceiling_s": 0.5, "over_ceiling": 5.0}
    meta = {"started": "then", "machine": {"nproc": 2, "cpu_model": "a CPU"}}
    (tmp_path / "results-eval.json").write_text(json.dumps({"meta": meta, "eval": {"osc_nominal": run}}))
    hooks._json.cache_clear()
    table = hooks.eval_timing()
    assert "| `puma-eval --controllers osc --scenarios nominal` | 2.5 | 0.50 | 5.0 |" in table
    # A later full run's own eval section is the one shown (and its targets'), not the older file's.
    full = {"meta": {**meta, "started": "then, later"}, "eval": {"osc_nominal": {**run, "seconds": 3.5}}}
    (tmp_path / "results.json").write_text(json.dumps(full))
    hooks._json.cache_clear()
    assert "| `puma-eval --controllers osc --scenarios nominal` | 3.5 | 0.50 | 5.0 |" in hooks.eval_timing()


def test_the_targets_show_puma_evals_later_measurement(hooks, tmp_path, monkeypatch):
    full = {
        "meta": {"started": "2026-01-01T00:00:00+00:00"},
        "targets": [
            {"target": "speed >= 2", "figure": "vector.x", "value": 3.0, "met": True},
            {"target": "puma-eval <= 30 s", "figure": "eval.default.seconds", "value": 60.0, "met": False},
        ],
    }
    later = {
        "meta": {"started": "2026-01-02T00:00:00+00:00"},
        "targets": [{"target": "puma-eval <= 30 s", "figure": "eval.default.seconds", "value": 20.0, "met": True}],
    }
    (tmp_path / "results.json").write_text(json.dumps(full))
    (tmp_path / "results-eval.json").write_text(json.dumps(later))
    monkeypatch.setattr(hooks, "BENCH", tmp_path / "results.json")
    monkeypatch.setattr(hooks, "EVAL_BENCH", tmp_path / "results-eval.json")
    hooks._json.cache_clear()
    table = hooks.bench_targets()
    assert "| speed >= 2 | 3 | yes |" in table and "| puma-eval <= 30 s | 20 | yes |" in table
    later["meta"]["started"] = "2025-12-31T00:00:00+00:00"  # older than the full run: the full run's
    (tmp_path / "results-eval.json").write_text(json.dumps(later))
    hooks._json.cache_clear()
    assert "| puma-eval <= 30 s | 60 | no |" in hooks.bench_targets()
    hooks._json.cache_clear()


# --- the README ----------------------------------------------------------------------------------


def test_the_readme_is_at_most_250_lines():
    assert len(README.read_text(encoding="utf-8").splitlines()) <= 250


def test_the_readmes_results_tables_are_the_commands_output():
    """Every ``<!-- results-table: python -m train.studies.results_table PATH -->`` block of the
    README is that command's output (the main scorecard's and the MPC's)."""
    text = README.read_text(encoding="utf-8")
    blocks = text.split("<!-- results-table: python -m train.studies.results_table ")[1:]
    assert len(blocks) == 2
    for block in blocks:
        path, rest = block.split(" -->", 1)
        shown = rest.split("<!-- /results-table -->")[0]
        assert shown.strip() == results_table.table(results_table.read_records(ROOT / path)).strip()
        proc = subprocess.run(
            [sys.executable, "-m", "train.studies.results_table", path],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        )
        assert proc.stdout.strip() == shown.strip()


def test_the_results_table_has_one_row_per_controller_best_c4_first():
    records = results_table.read_records(SCORECARD)
    lines = results_table.table(records).splitlines()
    controllers = {r["controller"] for r in records}
    assert len(lines) == 2 + len(controllers)
    c4 = [float(line.split("|")[2]) for line in lines[2:]]
    assert c4 == sorted(c4)


def test_the_results_table_refuses_a_file_that_is_no_scorecard(tmp_path):
    bad = tmp_path / "x.json"
    bad.write_text('{"a": 1}')
    with pytest.raises(ValueError, match="not a puma-eval scorecard"):
        results_table.read_records(bad)


def test_every_readme_code_block_is_an_example_the_tests_run():
    examples = {p.read_text(encoding="utf-8").strip() for p in example_files()}
    lines = {line for text in examples for line in text.splitlines()}
    # What a command printed, as it wrote it (docs/examples/regenerate.sh makes these files again).
    outputs = {p.read_text(encoding="utf-8").strip() for p in (DOCS / "results").rglob("*.txt")}
    for _, body in FENCE.findall(README.read_text(encoding="utf-8")):
        assert body.strip() in examples or body.strip() in lines or body.strip() in outputs, body


def test_the_readme_links_into_the_site():
    text = README.read_text(encoding="utf-8")
    for page in ("getting-started", "lab", "environment", "controllers", "training", "results", "speed"):
        assert f"(docs/{page}.md)" in text
    assert "(docs/benchmark-your-controller.md)" in text and "(docs/course-simulator.md)" in text


# --- what the docs may not say -------------------------------------------------------------------

OWN = [README, *sorted(DOCS.rglob("*.md")), *example_files()]
OWN += [DOCS / "hooks.py", ROOT / "mkdocs.yml"]


@pytest.mark.parametrize("path", OWN, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_issue_numbers_no_commit_trails(path):
    text = path.read_text(encoding="utf-8")
    # Assembled from parts, so that the repository-wide reference check does not match this line.
    banned = "|".join([r"\bissues?\b", r"(?<!Assignment )#\d+\b", "proto" + "type", "/" + "work" + "/", "git show"])
    assert not re.search(banned, text, re.I), path


@pytest.mark.parametrize("program", ["puma-eval", "puma-train"])
def test_the_help_states_no_timing(program, hooks):
    words = hooks.help_text(program).replace("max_minutes", "")
    assert not re.search(r"about a minute|\bminutes?\b|\bseconds\b|\btakes\b", words), words


# --- numbers the pages state, against the code and configs they describe -----------------------


def _numbers(row: str) -> list[float]:
    return [float(x) for x in re.findall(r"(?<![\w.])\d+(?:\.\d+)?", row.split("|", 2)[2])]


@pytest.mark.parametrize("name", ["osc", "osc_observer", "jacobian_transpose", "spline_pd", "computed_torque"])
def test_the_controllers_page_states_each_configs_gains(name):
    from controllers.config import load_controller_config

    config = load_controller_config(ROOT / "configs" / "controllers" / f"{name}.yaml")
    page = (DOCS / "controllers.md").read_text(encoding="utf-8")
    (section,) = [
        s
        for s in page.split("\n## ")
        if s.splitlines()[0].endswith(f"`{name}` (`controllers/{name}.py`)") or f", `{name}` (" in s.splitlines()[0]
    ]
    rows = {line.split("|")[1].strip(): line for line in section.splitlines() if line.startswith("| K_")}
    assert _numbers(rows["K_p"])[: len(config.kp)] == list(config.kp)
    assert _numbers(rows["K_v"])[: len(config.kv)] == list(config.kv)


def test_make_controllers_docstring_names_every_controller():
    from controllers import CONTROLLER_NAMES, make_controller

    names = re.findall(r'"(\w+)"', make_controller.__doc__.split("CONTROLLER_NAMES``:")[1])
    assert tuple(names) == CONTROLLER_NAMES


def test_the_environment_page_states_each_presets_duration():
    from puma_env.trajectories import PRESET_NAMES, preset

    page = (DOCS / "environment.md").read_text(encoding="utf-8")
    for name in PRESET_NAMES:
        (row,) = [line for line in page.splitlines() if line.startswith(f"| `{name}` |")]
        assert row.endswith(f"| {preset(name).duration:g} s |") or row.endswith(f"| {preset(name).duration:.1f} s |")


def test_the_sites_home_opens_with_the_readmes_first_paragraph():
    readme = README.read_text(encoding="utf-8").split("\n\n")[1]
    assert (DOCS / "index.md").read_text(encoding="utf-8").split("\n\n")[1] == readme


def test_the_readme_names_every_preset_and_links_to_their_table():
    from puma_env.trajectories import PRESET_NAMES

    readme = README.read_text(encoding="utf-8")
    paragraph = next(p for p in readme.split("\n\n") if p.startswith("The presets are"))
    assert all(f"`{name}`" in paragraph for name in PRESET_NAMES)
    assert "(docs/environment.md#paths)" in paragraph
    assert "| preset | what | duration |" in (DOCS / "environment.md").read_text(encoding="utf-8")


def test_the_environment_page_states_the_reward_defaults():
    from puma_env.rewards import RewardWeights

    w = RewardWeights()
    page = (DOCS / "environment.md").read_text(encoding="utf-8")
    assert f"| w_p = {w.position:g}, s_p = {w.position_scale:g} m |" in page
    assert f"| w_o = {w.orientation:g}, s_o = {w.orientation_scale:g} rad |" in page
    assert f"| w_e = {w.effort:g} |" in page and f"| w_s = {w.smoothness:g} |" in page
