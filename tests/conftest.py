"""Shared test setup, chosen before mujoco and torch are imported: headless rendering, one thread each.

pytest runs the suite on one pytest-xdist worker per core (``-n auto`` in pyproject.toml), so a
second torch or OpenMP thread in a worker only competes with the other workers for the cores.
Every test starts in its own empty folder, so nothing it writes (puma-eval's ``runs/``, MuJoCo's
``MUJOCO_LOG.TXT``) lands in the checkout and no test depends on where pytest was started.
"""

import ctypes.util
import os
import signal

import pytest

pytest_plugins = ["pytester"]  # tests of the suite's own plugins (test_cpu_report.py)

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("OMP_NUM_THREADS", "1")  # read by torch and OpenBLAS when they load, and by subprocesses

# A suite started with Ctrl-C ignored (a background job of a non-interactive shell, nohup; its
# workers inherit it) left the tests of the CLIs' Ctrl-C handling waiting a minute each for a
# SIGINT that never came: they test Python's own handling, which each worker gets back here.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


EGL_MISSING = "libEGL is not installed: rendering offscreen with MUJOCO_GL=egl needs it (Debian: apt install libegl1)"


def pytest_collection_modifyitems(items):
    """Under ``--dist loadgroup`` the tests that share a module- or class-scoped fixture (a training
    run, a benchmark run) go to one worker, so it is built once; every other test goes wherever a
    worker is free. Tests marked ``needs_egl`` are skipped, saying why, where libEGL is missing."""
    no_egl = ctypes.util.find_library("EGL") is None
    for item in items:
        if no_egl and item.get_closest_marker("needs_egl"):
            item.add_marker(pytest.mark.skip(reason=EGL_MISSING))
        info = getattr(item, "_fixtureinfo", None)  # pytest's record of the fixtures an item uses
        if info is None:
            continue
        scopes = {defs[-1].scope for defs in info.name2fixturedefs.values() if defs}
        if "module" in scopes:
            item.add_marker(pytest.mark.xdist_group(item.getparent(pytest.Module).nodeid))
        elif "class" in scopes:
            item.add_marker(pytest.mark.xdist_group(item.getparent(pytest.Class).nodeid))


@pytest.fixture(autouse=True)
def _in_its_own_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)


@pytest.fixture(scope="session", autouse=True)
def _sb3_logs_in_the_sessions_folder(tmp_path_factory):
    """SB3 makes a folder ``SB3-<time>`` in the system's temp dir at every ``learn`` of a model
    without a logger of its own (``$SB3_LOGDIR`` if set): the tests' go into pytest's folder."""
    os.environ.setdefault("SB3_LOGDIR", str(tmp_path_factory.mktemp("sb3_logs")))


@pytest.fixture(scope="module")
def circles():
    """The lab's C4 path: three circles with parabolic blends."""
    from puma_env.trajectories import preset  # after MUJOCO_GL is set

    return preset("blended_circles")
