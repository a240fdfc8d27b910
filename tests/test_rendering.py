"""Rendering fails with a clear error, never with a process abort; ``human`` works under Xvfb; a
frame puts the target marker on the desired point and the next frame reuses the renderer.

Every case runs in a subprocess with its own environment variables: MuJoCo reads ``MUJOCO_GL``
when it is imported, and a failure that aborts must not take pytest down with it. The viewer under
Xvfb needs a display server, so it is marked ``slow``: ``pytest -m slow`` runs it (CI does). What
renders through EGL is marked ``needs_egl``: skipped, saying why, where libEGL is missing.
"""

from __future__ import annotations

import ctypes.util
import json
import os
import select
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
# A display number with no server behind it (no X socket of that number).
UNUSED_DISPLAY = next(f":{n}" for n in range(7357, 7457) if not Path(f"/tmp/.X11-unix/X{n}").exists())

RENDER = """
import os, sys
import glfw

glfw_inits = []  # every use of GLFW starts with glfw.init(): count the calls
_init = glfw.init
glfw.init = lambda: glfw_inits.append(1) or _init()

import gymnasium as gym
import puma_env
from puma_env.rendering import RenderingUnavailable

mode = sys.argv[1]
try:
    env = gym.make("PumaTrack-v0", render_mode=mode, width=64, height=48)
    env.reset(seed=0)
    frame = env.render()
    for _ in range(3):
        env.step(env.action_space.sample() * 0)
    env.close()
except RenderingUnavailable as error:
    print("glfw.init calls:", len(glfw_inits))
    print(error)
    sys.exit(3)
print("frame:", None if frame is None else frame.shape)
"""


def run(mode: str, env_vars: dict[str, str | None], prefix: tuple[str, ...] = ()) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    env.update({k: v for k, v in env_vars.items() if v is not None})
    env["PYTHONPATH"] = str(REPO)
    cmd = [*prefix, sys.executable, "-c", textwrap.dedent(RENDER), mode]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)


def one_line(text: str) -> str:
    return " ".join(text.split())


@pytest.mark.parametrize("backend", [None, "egl", "osmesa", "EGL"])  # the window reads no MUJOCO_GL: its case too
def test_human_without_display_raises_before_any_glfw_call(backend):
    proc = run("human", {"MUJOCO_GL": backend})
    assert proc.returncode == 3, proc.stderr  # our error; an abort would be -6 (SIGABRT)
    out = one_line(proc.stdout)
    assert out.startswith("glfw.init calls: 0")  # refused when the env is made, before any GLFW call
    assert "render_mode='human' opens a window and needs a display, but DISPLAY is not set" in out
    assert "MUJOCO_GL" in out and "render_mode='rgb_array' and MUJOCO_GL=egl (or osmesa)" in out


@pytest.mark.parametrize("backend", [None, "glfw"])
def test_rgb_array_without_display_or_headless_backend_names_mujoco_gl_egl(backend):
    proc = run("rgb_array", {"MUJOCO_GL": backend})
    assert proc.returncode == 3, proc.stderr
    out = one_line(proc.stdout)
    assert out.startswith("glfw.init calls: 0")
    assert "render_mode='rgb_array' has no OpenGL backend" in out and "DISPLAY is not set" in out
    assert "set MUJOCO_GL=egl (or osmesa)" in out


def test_a_display_without_a_server_is_an_error_not_an_abort():
    human = run("human", {"DISPLAY": UNUSED_DISPLAY})
    assert human.returncode == 3, human.stderr
    assert f"cannot open a window on the display (DISPLAY='{UNUSED_DISPLAY}')" in one_line(human.stdout)
    offscreen = run("rgb_array", {"DISPLAY": UNUSED_DISPLAY})
    assert offscreen.returncode == 3, offscreen.stderr
    out = one_line(offscreen.stdout)
    assert "render_mode='rgb_array': the OpenGL backend failed" in out and "set MUJOCO_GL=egl (or osmesa)" in out


@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is not None, reason="OSMesa is installed here: it works")
def test_osmesa_without_its_library_is_an_error_naming_the_backend():
    proc = run("rgb_array", {"MUJOCO_GL": "osmesa"})
    assert proc.returncode == 3, proc.stderr
    out = one_line(proc.stdout)
    assert "the OpenGL backend failed (MUJOCO_GL='osmesa'" in out and "libosmesa6" in out
    assert ".." not in out  # the backend's own message ends in its full stop, not in two


@pytest.mark.parametrize(
    ("value", "why"),
    [("EGL", "Gymnasium's renderer takes it in lower case, 'egl'"),
     (" egl", "Gymnasium's renderer takes it without spaces, 'egl'"),
     ("OSMesa ", "Gymnasium's renderer takes it in lower case and without spaces, 'osmesa'"),
     ("glx", "Gymnasium's renderer takes 'glfw', 'egl' or 'osmesa', or the variable unset")],
)  # fmt: skip
def test_a_mujoco_gl_gymnasium_refuses_is_named_as_set_when_the_env_is_made(value, why):
    # Before: MuJoCo took 'EGL', Gymnasium's renderer refused it at the first frame, and the message
    # showed the value folded (MUJOCO_GL=egl) and advised setting MUJOCO_GL=egl.
    proc = run("rgb_array", {"MUJOCO_GL": value})
    assert proc.returncode == 3, proc.stderr
    assert one_line(proc.stdout) == (
        f"glfw.init calls: 0 render_mode='rgb_array' cannot render with MUJOCO_GL={value!r}: {why}"
    )


@pytest.mark.needs_egl
def test_egl_renders_without_display():
    proc = run("rgb_array", {"MUJOCO_GL": "egl"})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "frame: (48, 64, 3)" in proc.stdout


@pytest.mark.needs_egl
def test_a_frame_larger_than_the_framebuffer_names_its_size_not_the_display():
    code = RENDER.replace("width=64, height=48", "width=100000, height=16")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.update({"MUJOCO_GL": "egl", "PYTHONPATH": str(REPO)})
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code), "rgb_array"], env=env,
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert proc.returncode == 3, proc.stdout + proc.stderr
    out = one_line(proc.stdout)
    assert "the OpenGL backend (MUJOCO_GL='egl'" in out and "has no framebuffer of width=100000 x height=16" in out
    assert "a smaller frame renders" in out and "set MUJOCO_GL" not in out  # the backend is set and works


@pytest.fixture
def xvfb_display(tmp_path):
    """A display of an Xvfb of this test's own. Xvfb picks the free display number itself and writes
    it to -displayfd: ``xvfb-run -a`` checks for a free number before starting the server, and two
    workers doing that at once can pick the same one."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (Debian: apt-get install xvfb)")
    log = tmp_path / "xvfb.log"
    read, write = os.pipe()
    cmd = ["Xvfb", "-displayfd", str(write), "-screen", "0", "640x480x24", "-nolisten", "tcp"]
    with log.open("w") as stderr:
        server = subprocess.Popen(cmd, pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=stderr)
    os.close(write)
    try:
        ready, _, _ = select.select([read], [], [], 30)
        number = os.read(read, 16).decode().strip() if ready else ""
        if not number.isdigit():  # it exited (or hangs) without a display
            server.kill()
            server.wait(timeout=30)
            pytest.fail(f"Xvfb did not start: {log.read_text()[-2000:]}")
        yield f":{number}"
    finally:
        os.close(read)
        server.terminate()
        server.wait(timeout=30)


@pytest.mark.slow  # needs a display server
@pytest.mark.parametrize("backend", [None, "GLFW", pytest.param("egl", marks=pytest.mark.needs_egl)])
def test_human_opens_the_viewer_under_xvfb(backend, xvfb_display):
    proc = run("human", {"MUJOCO_GL": backend, "DISPLAY": xvfb_display})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "frame: None" in proc.stdout  # human mode draws into the window and returns nothing


@pytest.mark.needs_egl
def test_a_frame_puts_the_target_on_the_desired_point_and_the_next_frame_reuses_the_renderer():
    code = """
        import json, gymnasium as gym
        import puma_env
        env = gym.make("PumaTrack-v0", render_mode="rgb_array", width=32, height=24)
        env.reset(seed=0)
        for _ in range(5):
            env.step(env.action_space.sample() * 0)
        base = env.unwrapped
        env.render()
        x_d = base.trajectory.sample(float(base.data.time))[0]
        target = base.data.mocap_pos[base._target_mocap]
        first = base._renderer._renderer
        env.render()
        print(json.dumps({"time": base.data.time, "x_d": list(x_d[:2]), "target": list(target),
                          "same renderer": base._renderer._renderer is first}))
        env.close()
    """
    env = {**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    seen = json.loads(proc.stdout.splitlines()[-1])
    (x, y), target = seen["x_d"], seen["target"]
    assert seen["time"] > 0 and abs(x - y) > 0.01  # a point of the path past its start, x and y apart
    assert target == pytest.approx([x, -0.04, y], abs=1e-12)  # in front of the arm, in the x-z plane
    assert seen["same renderer"]


@pytest.mark.needs_egl
def test_the_library_sets_no_environment_variable():
    code = """
        import os, mujoco, gymnasium as gym
        before = dict(os.environ)
        import puma_env, controllers, train.evaluation.cli
        env = gym.make("PumaTrack-v0", render_mode="rgb_array", width=32, height=24)
        env.reset(seed=0)
        env.render()
        env.close()
        print(dict(os.environ) == before)
    """
    env = {**os.environ, "MUJOCO_GL": "egl", "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env, capture_output=True, text=True)
    assert proc.stdout.strip() == "True", proc.stderr


def test_egl_tests_skip_with_the_reason_where_libegl_is_missing(monkeypatch):
    import conftest

    class Item:
        def __init__(self, needs_egl: bool) -> None:
            self.needs_egl, self.markers, self._fixtureinfo = needs_egl, [], None

        def get_closest_marker(self, name: str):
            return pytest.mark.needs_egl if self.needs_egl and name == "needs_egl" else None

        def add_marker(self, marker) -> None:
            self.markers.append(marker)

    monkeypatch.setattr(ctypes.util, "find_library", lambda name: None if name == "EGL" else "lib" + name)
    egl, other = Item(True), Item(False)
    conftest.pytest_collection_modifyitems([egl, other])
    assert [(m.name, m.kwargs["reason"]) for m in egl.markers] == [("skip", conftest.EGL_MISSING)]
    assert other.markers == []
