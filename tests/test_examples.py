"""Every code block the documentation shows runs.

A page's code block is either a doctest (a ``pycon`` block, run here with the page's other doctests
in order) or the inclusion of a file of ``docs/examples/`` (``--8<-- "docs/examples/NAME"``), and
those files run here:

* ``*.py``: each is executed as a script, in a fresh process from an empty folder;
* ``*.sh``: one command a line, each run in this process by the function its entry point calls
  (``puma-eval``, ``puma-train``, ``python -m``: the same code, without a fresh interpreter's
  seconds of imports per line). The quick ones (``QUICK``) run as they are, from a folder where
  ``configs``, ``docs`` and ``policies`` are the repository's; the others, which take minutes or a
  package index, are checked without the job: ``puma-train`` lines with ``--check`` (the config and
  every ``--set`` resolved), ``puma-eval`` lines through its parser and its own selection of the
  controllers and scenarios, ``python -m`` lines by their ``--help`` naming every option the line
  uses, ``pip install`` lines by the extras they name.
"""

from __future__ import annotations

import contextlib
import doctest
import functools
import importlib.util
import io
import os
import re
import runpy
import shlex
import shutil
import subprocess
import sys
import warnings
from pathlib import Path
from unittest import mock

import pytest
from example_files import EXAMPLES, example_files

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(p for p in DOCS.rglob("*.md") if "results" not in p.relative_to(DOCS).parts)
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.M | re.S)
# A block that includes one file: `--8<-- "PATH"`, or the block form (PATH between two `--8<--`
# lines), which ruff's Markdown formatter leaves alone in a python block.
SNIPPET = re.compile(r'\A\s*--8<--(?: "([^"]+)"|\n([^\n"]+)\n--8<--)\s*\Z')
# The commands that run as they are (seconds each); the file order matters within a file.
QUICK = {
    "puma-eval --controllers osc --scenarios nominal",
    "puma-eval --controllers osc --scenarios nominal --json",
    "puma-eval --controllers osc --scenarios nominal --friction-scale 2 --torque-noise 0.01",
    "puma-eval --controllers osc docs/examples/osc_wrapper.py:MyController --scenarios nominal",
    "puma-train sac_smoke --out runs/smoke",
    "puma-eval --policy runs/smoke --controllers osc --scenarios nominal",
    "python -m benchmarks.pumasim replay",
    "python -m benchmarks.pumasim geometry",
    "python -m train.studies.results_table docs/results/scorecard.json",
    "puma-identify benchmarks/pumasim/pumasim_step_log.tsv --out model.yaml",
}


def env_vars() -> dict[str, str]:
    path = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))
    return {**os.environ, "PYTHONPATH": path, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


def code_blocks(page: Path) -> list[tuple[str, str]]:
    return [(m.group(1), m.group(2)) for m in FENCE.finditer(page.read_text(encoding="utf-8"))]


def included(body: str) -> str | None:
    """The file a code block includes, or None when it is not an inclusion of one file."""
    match = SNIPPET.match(body)
    return None if match is None else match.group(1) or match.group(2)


def commands(path: Path) -> list[str]:
    """The commands of a shell example: one a line, without comments and output redirections."""
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        line = line.split("  #")[0].strip()
        if line and not line.startswith("#"):
            lines.append(line.split(" > ")[0].strip())
    return lines


# --- what the pages show -------------------------------------------------------------------------


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_code_block_is_a_doctest_or_an_example_file(page):
    for language, body in code_blocks(page):
        if language == "pycon":
            continue
        name = included(body)
        assert name is not None, (page, body)
        target = ROOT / name
        assert target.is_file(), target
        if language != "text":  # a text block shows a command's output, not code
            assert target.parent == EXAMPLES, (page, target)


def test_every_example_is_shown_on_a_page():
    shown = {included(body) for page in PAGES for _, body in code_blocks(page)}
    missing = [p.name for p in example_files() if f"docs/examples/{p.name}" not in shown]
    assert missing == []


DOCTEST_PAGES = [p for p in PAGES if any(lang == "pycon" for lang, _ in code_blocks(p))]


@pytest.mark.parametrize("page", DOCTEST_PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_doctests_of_a_page_pass(page, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))
    text = "\n".join(body for lang, body in code_blocks(page) if lang == "pycon")
    test = doctest.DocTestParser().get_doctest(text, {}, page.name, str(page), 0)
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    runner = doctest.DocTestRunner(optionflags=flags)
    report: list[str] = []
    runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)


# --- the example files ---------------------------------------------------------------------------


@pytest.mark.parametrize("example", sorted(EXAMPLES.glob("*.py")), ids=lambda p: p.name)
def test_a_python_example_runs(example, tmp_path):
    proc = subprocess.run(
        [sys.executable, str(example)], cwd=tmp_path, env=env_vars(), capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-3000:]


def _workdir(tmp_path: Path) -> Path:
    for name in ("benchmarks", "configs", "docs", "policies"):
        (tmp_path / name).symlink_to(ROOT / name)
    return tmp_path


def _main(argv: list[str]) -> int:
    """Run one command's entry point in this process; its exit code (SystemExit included)."""
    try:
        if argv[0] == "puma-eval":
            from train.evaluation.cli import main

            return main(argv[1:])
        if argv[0] == "puma-train":
            from train.training.cli import main

            return main(argv[1:])
        if argv[0] == "puma-identify":
            from train.identify import main

            return main(argv[1:])
        assert argv[:2] == ["python", "-m"], argv
        with mock.patch.object(sys, "argv", [argv[2], *argv[3:]]), warnings.catch_warnings():
            warnings.filterwarnings("ignore", "'.*' found in sys.modules", RuntimeWarning)  # imported already
            runpy.run_module(argv[2], run_name="__main__", alter_sys=True)
        return 0
    except SystemExit as exit_:
        return exit_.code if isinstance(exit_.code, int) else (0 if exit_.code is None else 1)


def _run(command: str, cwd: Path) -> str:
    """Run a command in this process from ``cwd``, as its entry point would; returns its stdout."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = _main(shlex.split(command))
    assert code == 0, f"{command}: {err.getvalue()[-3000:]}"
    return out.getvalue()


def _check_puma_eval(argv: list[str]) -> None:
    from train.evaluation import cli
    from train.evaluation.selection import names_of, select_controllers, select_scenarios
    from train.evaluation.specs import BASELINES, discover_policies

    shipped, _ = discover_policies()
    args = cli.build_parser(shipped).parse_args(argv)
    names = names_of(args.controllers)
    builtin = [n for n in names or [] if ":" not in n and "@" not in n]
    select_controllers(builtin or None, shipped, [], True)
    for name in names or []:
        if "@" in name:  # a baseline on a model: a built-in one, or a file an earlier line writes
            base, model = name.split("@")
            assert base in BASELINES and (model in ("seed", "pumasim") or model.endswith(".yaml")), name
    for name in names or []:
        if ":" in name:
            assert (ROOT / name.split(":")[0]).is_file(), name
    if args.scenarios is not None:
        select_scenarios(names_of(args.scenarios))
    for path in args.trajectory:
        assert (ROOT / path).is_file() or "/" not in path, path


def _check_puma_train(argv: list[str], cwd: Path) -> None:
    argv = [a for a in argv if a != "--resume"]  # the folder to resume is not there: check the config
    if "--check" not in argv:
        argv.append("--check")
    _run(shlex.join(["puma-train", *argv]), cwd)


@functools.cache
def _help(module: str) -> str:
    return _run(f"python -m {module} --help", ROOT)


def _check_module(argv: list[str]) -> None:
    module, args = argv[0], argv[1:]
    text = _help(module)
    for option in (a.split("=")[0] for a in args if a.startswith("-")):
        assert option in text, f"python -m {module}: {option} is not in its --help"


def _check_pip(argv: list[str]) -> None:
    section = (ROOT / "pyproject.toml").read_text().split("[project.optional-dependencies]")[1].split("\n[")[0]
    extras = re.findall(r"^(\w+) = \[", section, re.M)
    for spec in argv[1:]:
        if spec.startswith(".["):
            assert set(spec[2:-1].split(",")) <= set(extras), spec


def check(command: str, cwd: Path) -> None:
    """Run a quick command; check a long one without running its job (see the module doc)."""
    if command in QUICK:
        _run(command, cwd)
        return
    for part in command.split(" && "):
        argv = shlex.split(part)
        if argv[0] == "puma-eval":
            _check_puma_eval(argv[1:])
        elif argv[0] == "puma-train":
            _check_puma_train(argv[1:], cwd)
        elif argv[0] == "puma-identify":  # a line that writes into the repository: its arguments only
            from train.identify import build_parser

            assert (ROOT / build_parser().parse_args(argv[1:]).log).is_file(), part
        elif argv[:2] == ["python", "-m"]:
            _check_module(argv[2:])
        elif argv[:2] == ["pip", "install"]:
            _check_pip(argv[1:])
        elif argv[0] == "pytest":  # the test command: CI runs it word for word
            assert f"&& {part} || exit" in (ROOT / ".ci" / "run").read_text(), part
        elif argv[0] == "optuna":  # RL Zoo's tuning: tests/test_zoo.py runs it at a tiny size
            assert shutil.which("optuna") or importlib.util.find_spec("optuna"), part
        else:
            raise AssertionError(f"no check for {part!r}")


@pytest.mark.parametrize("example", sorted(EXAMPLES.glob("*.sh")), ids=lambda p: p.name)
def test_a_shell_example_runs_or_checks(example, tmp_path, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))
    cwd = _workdir(tmp_path)
    for command in commands(example):
        check(command, cwd)


def test_the_install_lines_are_the_readmes_and_ci_runs_the_test_line():
    lines = (EXAMPLES / "install.sh").read_text().splitlines()
    readme = (ROOT / "README.md").read_text()
    assert all(line in readme for line in lines)
    test_command = lines[1].split("  #")[0].strip()
    assert f"{test_command} || exit" in (ROOT / ".ci" / "run").read_text()
