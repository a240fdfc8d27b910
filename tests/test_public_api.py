"""The package's top level: its public classes, functions and submodules after a bare ``import puma_env``,
without importing the optional stable-baselines3 (or torch) or the env's simulation stack up front."""

from __future__ import annotations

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


def test_a_bare_import_reaches_the_env_class_and_its_help():
    out = run_python(
        """
        import pydoc
        import puma_env
        cls = puma_env.env.PumaTrackEnv
        assert puma_env.PumaTrackEnv is cls
        text = pydoc.render_doc(cls, renderer=pydoc.plaintext)
        assert "class PumaTrackEnv" in text, text[:200]
        help(puma_env.env.PumaTrackEnv)
        print("ok")
        """
    )
    assert out.endswith("ok\n")


def test_every_public_name_resolves_and_is_listed():
    pytest.importorskip("stable_baselines3")  # the SB3 vec env is an optional extra
    out = run_python(
        """
        import puma_env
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
        print(len(puma_env.__all__))
        """
    )
    assert int(out) >= 10


def test_an_unknown_name_raises_attribute_error():
    out = run_python(
        """
        import puma_env
        try:
            puma_env.PumaTrackEnvv
        except AttributeError as error:
            print(error)
        """
    )
    assert out == "module 'puma_env' has no attribute 'PumaTrackEnvv'\n"


def test_importing_the_package_imports_neither_stable_baselines3_nor_torch():
    out = run_python(
        """
        import sys
        import puma_env
        import gymnasium as gym
        heavy = sorted(m for m in sys.modules if m.split(".")[0] in ("stable_baselines3", "torch", "mujoco"))
        print(heavy)
        puma_env.PumaTrackEnv, puma_env.PumaTrackVectorEnv, puma_env.load_model
        print(sorted(m for m in sys.modules if m.split(".")[0] in ("stable_baselines3", "torch")))
        assert gym.spec(puma_env.ENV_ID).entry_point == "puma_env.env:PumaTrackEnv"
        """
    )
    assert out == "[]\n[]\n"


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
