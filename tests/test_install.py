"""Install anywhere: configs and policies are package data, and a wheel works outside the checkout.

The wheel tests build the wheel, install it into a fresh venv and run ``puma-eval``,
``puma-train --help`` and ``make_controller`` in an empty folder. They need a package index (or a
pip cache), so they are marked ``slow``: ``pytest -m slow`` runs them (CI does).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

from puma_env.resources import configs_dir, data_dir, policies_dir

REPO = Path(__file__).resolve().parents[1]
# What a source tree may hold that is not part of the package build.
_NOT_SOURCE = shutil.ignore_patterns(
    ".git", ".venv*", "venv", "runs", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache", ".ruff_cache"
)


def _files(root: Path) -> set[str]:
    return {p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts}


def test_package_data_is_the_repository_folders():
    """One copy: puma_env/data/configs and /policies are the repository's configs/ and policies/."""
    assert configs_dir() == (REPO / "configs").resolve()
    assert policies_dir() == (REPO / "policies").resolve()
    assert (data_dir() / "configs" / "controllers" / "osc.yaml").read_text() == (
        REPO / "configs" / "controllers" / "osc.yaml"
    ).read_text()


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel, built from a copy of the source tree (the checkout gets no build/ folder)."""
    root = tmp_path_factory.mktemp("wheel")
    source = root / "src"
    shutil.copytree(REPO, source, symlinks=True, ignore=_NOT_SOURCE)
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(root / "dist"), str(source)]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)
    (path,) = (root / "dist").glob("puma_env-*.whl")
    return path


@pytest.mark.slow  # pip fetches the build backend
def test_wheel_holds_every_config_and_policy_file(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for folder in ("configs", "policies"):
        expected = {f"puma_env/data/{folder}/{name}" for name in _files(REPO / folder)}
        assert expected and expected <= names, sorted(expected - names)
    assert "puma_env/assets/puma_planar.xml" in names


@pytest.mark.slow  # pip fetches the build backend and the core dependencies
def test_wheel_runs_from_an_empty_folder(wheel, tmp_path):
    """A fresh venv with the wheel (core dependencies only): the CLIs and make_controller work in an
    empty folder, and read the installed package, not this checkout."""
    env_dir = tmp_path / "venv"
    venv.create(env_dir)  # no pip of its own: this pip installs into it (--python, pip >= 22.3)
    bin_dir = env_dir / "bin"
    # --no-compile: byte-compiling the dependencies is half of the install's time and none of what
    # is tested here (Python compiles what it imports either way).
    install = [sys.executable, "-m", "pip", "--python", str(bin_dir / "python"), "install", "-q", "--no-compile"]
    subprocess.run([*install, str(wheel)], check=True, timeout=600)
    empty = tmp_path / "empty"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env['PATH']}"

    def run(*cmd: str) -> str:
        proc = subprocess.run(cmd, cwd=empty, env=env, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        return proc.stdout + proc.stderr

    code = (
        "import puma_env, controllers; from controllers import make_controller; "
        "from puma_env.trajectories import word_path; "
        "print(puma_env.__file__); print(type(make_controller('osc')).__name__); print(word_path('Hi, 2!').duration)"
    )
    where, name, duration = run("python", "-c", code).split()
    assert Path(where).is_relative_to(env_dir) and name == "OperationalSpaceController"
    from puma_env.trajectories import word_path

    assert float(duration) == word_path("Hi, 2!").duration  # the font is a dependency of the wheel
    # The wheel's shipped configs and policies are the checkout's (its configs/*.yaml, policies/*/model.zip).
    configs = ", ".join(sorted(p.stem for p in (REPO / "configs").glob("*.yaml")))
    assert f"shipped one: {configs}" in " ".join(run("puma-train", "--help").split())
    policies = ", ".join(sorted(p.parent.name for p in (REPO / "policies").glob("*/model.zip")))
    assert f"learned policies (SAC, PPO): {policies}" in " ".join(run("puma-eval", "--help").split())
    # Core dependencies only: no matplotlib, so the figures are skipped with a note, not a traceback.
    out = run("puma-eval", "--controllers", "osc", "--scenarios", "circle", "--no-progress", "--out", "out")
    assert "matplotlib is not installed (pip install 'puma-env[plot]'): skipping the figures" in out
    record = json.loads(Path(empty / "out" / "scorecard.json").read_text())[0]
    assert record["controller"] == "osc" and record["steps"] == 500 and not record["terminated"]
    assert sorted(p.name for p in empty.iterdir()) == ["out"]


def test_puma_train_takes_a_shipped_config_by_name(tmp_path, monkeypatch):
    from train.training.cli import config_path, shipped_configs

    monkeypatch.chdir(tmp_path)  # no configs/ folder here
    assert {"sac_torque", "sac_residual", "sac_smoke", "ppo_torque", "ppo_smoke"} <= set(shipped_configs())
    assert config_path("sac_smoke") == configs_dir() / "sac_smoke.yaml"
    (tmp_path / "sac_smoke").write_text("total_steps: 10\n")  # a file of that name wins
    assert config_path("sac_smoke") == Path("sac_smoke")
    with pytest.raises(ValueError, match=r"'sac_nope' is neither a file nor a shipped config \(ppo_residual, "):
        config_path("sac_nope")


def test_puma_eval_without_matplotlib_skips_the_figures_with_a_note(tmp_path, monkeypatch, capsys):
    import importlib.util

    from train.evaluation import cli as evaluate

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "matplotlib" else real(name, *a))
    out = tmp_path / "out"
    assert evaluate.main(["--controllers", "osc", "--scenarios", "circle", "--no-progress", "--out", str(out)]) == 0
    assert "matplotlib is not installed (pip install 'puma-env[plot]'): skipping the figures" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["scorecard.csv", "scorecard.json", "scorecard.md"]
