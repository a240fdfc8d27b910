"""A Ctrl-C while a command line loads (its imports: NumPy, MuJoCo, the first ~0.4 s) gets one line
and exit code 130, not Python's traceback, through each way of starting it: the console scripts
``pyproject.toml`` names and ``python -m``.

Each run is a fresh interpreter (the imports are what is tested), given a real SIGINT by an audit
hook at the moment it imports a chosen module: ``mujoco`` (a KeyboardInterrupt in Python code) or
``mujoco._structs``, which MuJoCo's extension ``mujoco._specs`` imports while it initializes, so the
Ctrl-C reaches the user as the ImportError "initialization failed" that extension raises for it.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from step_logs import LOG

ROOT = Path(__file__).resolve().parents[1]

# The run, after the hook: a console script (MODULE:ATTR) is called as its installed wrapper calls
# it; a module is run as `python -m` runs it.
START = """
import os, signal, sys

signal.signal(signal.SIGINT, signal.default_int_handler)  # Python's own, even where the parent ignores SIGINT


def ctrl_c(event, args):
    if event == "import" and args[0] == {module!r}:
        os.kill(os.getpid(), signal.SIGINT)


sys.addaudithook(ctrl_c)
sys.argv = {argv!r}
entry = {entry!r}
if ":" in entry:
    from importlib import import_module

    name, _, attr = entry.partition(":")
    sys.exit(getattr(import_module(name), attr)())
import runpy

runpy.run_module(entry, run_name="__main__", alter_sys=True)
"""

INTERRUPTED = {
    "puma-eval": "puma-eval: interrupted before the run began; nothing was run",
    "puma-train": "puma-train: interrupted before the training began; nothing was trained",
    "puma-identify": "puma-identify: interrupted before the fit began; nothing was written",
}
MODULES = {"puma-eval": "train.evaluation", "puma-train": "train", "puma-identify": "train.identify"}


def _scripts() -> dict[str, str]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["scripts"]


def _arguments(command: str, out: Path) -> list[str]:
    return {
        "puma-eval": ["--controllers", "osc", "--scenarios", "nominal", "--out", str(out)],
        "puma-train": ["sac_smoke", "--out", str(out), "-q"],
        "puma-identify": [str(LOG), "--out", str(out / "model.yaml")],
    }[command]


@pytest.mark.parametrize("at", ["mujoco", "mujoco._structs"], ids=["python-code", "extension-init"])
@pytest.mark.parametrize("how", ["script", "python -m"])
@pytest.mark.parametrize("command", sorted(INTERRUPTED))
def test_ctrl_c_while_the_command_line_loads_gets_one_line(command: str, how: str, at: str, tmp_path: Path) -> None:
    # Before, puma-eval's and puma-identify's scripts and every `python -m` but `python -m train`
    # imported the command line outside any handler; and a Ctrl-C in MuJoCo's extension was an
    # ImportError, which the one handler there was (puma-train's) let through.
    out = tmp_path / "out"
    entry = _scripts()[command] if how == "script" else MODULES[command]
    program = START.format(module=at, argv=[command, *_arguments(command, out)], entry=entry)
    done = subprocess.run(
        [sys.executable, "-c", program], cwd=ROOT, capture_output=True, text=True, timeout=120, check=False
    )
    assert (done.returncode, done.stderr, done.stdout) == (130, INTERRUPTED[command] + "\n", ""), done.stderr
    assert not out.exists()


def test_every_console_script_goes_through_the_launcher() -> None:
    assert _scripts() == {
        "puma-eval": "train.launch:puma_eval",
        "puma-train": "train.launch:puma_train",
        "puma-identify": "train.launch:puma_identify",
    }
