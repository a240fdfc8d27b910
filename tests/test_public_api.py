"""The package's top level: its public classes, functions and submodules after a bare ``import puma_env``,
without importing the optional stable-baselines3 (or torch) or the env's simulation stack up front.

The first four tests read their parts of one fresh interpreter (``bare_import``), which checks them in
an order where none can hide another: the modules a bare import loads, before any name is touched;
the env class through the lazy ``puma_env.env``; what that and the other names load; the class's help;
an unknown name; and last the public names, whose SB3 vec env does import stable-baselines3. Each part
records its own outcome.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import textwrap

import pytest


def run_python(code: str) -> str:
    """Run ``code`` in a fresh interpreter (so nothing this test session imported counts); its stdout."""
    result = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=120, check=False
    )
    assert result.returncode == 0, result.stderr
    return result.stdout


HAS_SB3 = importlib.util.find_spec("stable_baselines3") is not None  # the SB3 vec env is an optional extra

_BARE_IMPORT = """
import json, sys, traceback

import puma_env
import gymnasium as gym

parts = {}


def part(name, check):
    try:
        parts[name] = {"ok": True, "out": check()}
    except BaseException:
        parts[name] = {"ok": False, "out": traceback.format_exc()}


def heavy(roots):
    return sorted(m for m in sys.modules if m.split(".")[0] in roots)


def loaded_up_front():
    return [heavy(("stable_baselines3", "torch", "mujoco"))]


part("loaded_up_front", loaded_up_front)


def reference_submodules():
    # First, before any other name: a submodule another import loads would hide one left out of _LAZY.
    names = ("model", "rewards", "plants", "robot_model", "identification", "rendering", "resources")
    return [getattr(puma_env, name).__name__ for name in names]


part("reference_submodules", reference_submodules)


def env_class():
    cls = puma_env.env.PumaTrackEnv
    assert puma_env.PumaTrackEnv is cls
    return "ok"


def env_help():
    import contextlib
    import io
    import pydoc

    cls = puma_env.env.PumaTrackEnv
    text = pydoc.render_doc(cls, renderer=pydoc.plaintext)
    assert "class PumaTrackEnv" in text, text[:200]
    with contextlib.redirect_stdout(io.StringIO()):  # help() pages to stdout; the parts go out as JSON
        help(puma_env.env.PumaTrackEnv)
    return "ok"


def loaded_by_the_names():
    puma_env.PumaTrackEnv, puma_env.PumaTrackVectorEnv, puma_env.load_model
    assert gym.spec(puma_env.ENV_ID).entry_point == "puma_env.env:PumaTrackEnv"
    return heavy(("stable_baselines3", "torch"))


def unknown_name():
    try:
        puma_env.PumaTrackEnvv
    except AttributeError as error:
        return str(error)
    return "no AttributeError"


def public_names():
    import puma_env.env, puma_env.model, puma_env.sb3, puma_env.vector

    expected = {
        "PumaTrackEnv": puma_env.env.PumaTrackEnv,
        "PumaTrackVectorEnv": puma_env.vector.PumaTrackVectorEnv,
        "PumaTrackSB3VecEnv": puma_env.sb3.PumaTrackSB3VecEnv,
        "load_model": puma_env.model.load_model,
    }
    for name in puma_env.__all__:
        value = getattr(puma_env, name)
        assert expected.get(name, value) is value, name
    assert set(expected) <= set(puma_env.__all__)
    assert {"kinematics", "trajectories", "env", "vector", "ENV_ID"} <= set(puma_env.__all__)
    assert set(puma_env.__all__) <= set(dir(puma_env))
    from puma_env import PumaTrackSB3VecEnv, PumaTrackVectorEnv, trajectories

    assert trajectories.check_feasible is not None
    return len(puma_env.__all__)


part("env_class", env_class)
part("loaded_by_the_names", loaded_by_the_names)
part("env_help", env_help)
part("unknown_name", unknown_name)
if sys.argv[1:] == ["sb3"]:
    part("public_names", public_names)
print(json.dumps(parts))
"""


@pytest.fixture(scope="module")
def bare_import(tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("bare_import")
    args = [sys.executable, "-c", _BARE_IMPORT, *(["sb3"] if HAS_SB3 else [])]
    result = subprocess.run(args, capture_output=True, text=True, timeout=120, check=False, cwd=folder)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def _out(parts: dict, name: str):
    assert parts[name]["ok"], parts[name]["out"]
    return parts[name]["out"]


def test_a_bare_import_reaches_the_env_class_and_its_help(bare_import: dict):
    assert _out(bare_import, "env_class") == "ok"
    assert _out(bare_import, "env_help") == "ok"


def test_every_public_name_resolves_and_is_listed(bare_import: dict):
    if not HAS_SB3:
        pytest.skip("stable-baselines3 is not installed (the SB3 vec env is an optional extra)")
    assert _out(bare_import, "public_names") >= 10


def test_the_reference_pages_submodules_are_reached_from_the_top_level_in_any_order(bare_import: dict):
    # Before: puma_env.model raised AttributeError until another import had loaded it.
    names = ["model", "rewards", "plants", "robot_model", "identification", "rendering", "resources"]
    assert _out(bare_import, "reference_submodules") == [f"puma_env.{name}" for name in names]


def test_an_unknown_name_raises_attribute_error(bare_import: dict):
    assert _out(bare_import, "unknown_name") == "module 'puma_env' has no attribute 'PumaTrackEnvv'"


def test_importing_the_package_imports_neither_stable_baselines3_nor_torch(bare_import: dict):
    assert _out(bare_import, "loaded_up_front") == [[]]
    assert _out(bare_import, "loaded_by_the_names") == []


def test_without_stable_baselines3_the_package_works_and_names_the_extra():
    # sys.modules[name] = None makes Python treat the package as not installed.
    out = run_python(
        """
        import sys
        sys.modules["stable_baselines3"] = None
        import pydoc
        import puma_env
        assert "PumaTrackSB3VecEnv" not in puma_env.__all__ and "PumaTrackSB3VecEnv" not in dir(puma_env)
        assert "class PumaTrackEnv" in pydoc.render_doc(puma_env, renderer=pydoc.plaintext)
        try:
            puma_env.PumaTrackSB3VecEnv
        except ModuleNotFoundError as error:
            print(error)
        """
    )
    assert out == (
        "puma_env.PumaTrackSB3VecEnv needs stable-baselines3, which is not installed; "
        "install the 'rl' extra: pip install 'puma-env[rl]'\n"
    )
