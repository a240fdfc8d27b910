"""Rendering that fails with a message instead of a crash.

MuJoCo draws through an OpenGL backend chosen by the ``MUJOCO_GL`` environment variable, which
mujoco reads when it is imported (this package never sets it): ``glfw`` (the default; needs a
display), ``egl`` (headless: a GPU, or Mesa's software renderer) or ``osmesa`` (headless, software).
Left alone, Gymnasium's MuJoCo viewers fail badly when that backend cannot work: ``human`` without
a display aborts the whole process inside GLFW (an assertion in ``glfwGetVideoMode``), and
``rgb_array`` without a working backend ends in MuJoCo's ``FatalError`` about an OpenGL platform
library. ``check_render_mode`` (called when the env is made) and ``CheckedRenderer`` (Gymnasium's
``MujocoRenderer`` behind checks) raise ``RenderingUnavailable`` instead, naming what to set.
"""

from __future__ import annotations

import contextlib
import os
import sys
import warnings
from typing import Any, Literal

from puma_env.validation import check_whole

RenderMode = Literal["human", "rgb_array"]
HEADLESS_HINT = "set MUJOCO_GL=egl (or osmesa) in the environment before Python starts"


class RenderingUnavailable(RuntimeError):
    """The requested render mode cannot work in this process (no display, no OpenGL backend)."""


# What Gymnasium's ``MujocoRenderer`` takes as ``MUJOCO_GL``, as set (no case folding, no strip),
# or the variable unset; MuJoCo itself folds the case, strips spaces and knows more (glx, ...).
GYMNASIUM_BACKENDS: tuple[str, ...] = ("glfw", "egl", "osmesa")


def _backend() -> str:
    """The backend ``MUJOCO_GL`` names as MuJoCo reads it ('' when unset: GLFW, the default)."""
    return os.environ.get("MUJOCO_GL", "").strip().lower()


def _check_backend_name(render_mode: str) -> None:
    """``MUJOCO_GL`` as Gymnasium's offscreen renderer reads it (its human window does not): else it
    fails at the first frame, on a value MuJoCo took (``EGL``)."""
    value = os.environ.get("MUJOCO_GL")
    if value is None or value in GYMNASIUM_BACKENDS:
        return
    folded = value.strip().lower()
    if folded in GYMNASIUM_BACKENDS:
        how = [("in lower case", value.strip() != folded), ("without spaces", value != value.strip())]
        why = f"Gymnasium's renderer takes it {' and '.join(what for what, bad in how if bad)}, {folded!r}"
    else:
        why = "Gymnasium's renderer takes 'glfw', 'egl' or 'osmesa', or the variable unset"
    raise RenderingUnavailable(f"render_mode={render_mode!r} cannot render with MUJOCO_GL={value!r}: {why}")


def _display_names() -> str:
    """DISPLAY / WAYLAND_DISPLAY as set, for messages."""
    found = [f"{k}={os.environ[k]!r}" for k in ("DISPLAY", "WAYLAND_DISPLAY") if os.environ.get(k)]
    return ", ".join(found) or "DISPLAY is not set"


def has_display() -> bool:
    """Whether a window system is announced. On Linux and the BSDs GLFW needs an X11 (``DISPLAY``)
    or Wayland (``WAYLAND_DISPLAY``) server; macOS and Windows always have one."""
    if sys.platform in ("darwin", "win32", "cygwin"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _backend_text() -> str:
    value = os.environ.get("MUJOCO_GL")
    return "MUJOCO_GL is not set (GLFW, the default)" if value is None else f"MUJOCO_GL={value!r}"


def check_render_mode(render_mode: str | None) -> None:
    """Raise ``RenderingUnavailable`` now for what would fail at the first frame; reads the
    environment only (no OpenGL or GLFW call)."""
    if render_mode is not None and render_mode != "human":  # the window is GLFW's, whatever MUJOCO_GL says
        _check_backend_name(render_mode)
    if render_mode == "human" and not has_display():
        raise RenderingUnavailable(
            "render_mode='human' opens a window and needs a display, but DISPLAY is not set "
            f"({_backend_text()}; MUJOCO_GL=egl or osmesa renders offscreen only and opens no window). "
            "Run on a desktop or under a virtual display (xvfb-run python ...), or get frames without a "
            f"display with render_mode='rgb_array' and MUJOCO_GL=egl (or osmesa)."
        )
    if render_mode == "rgb_array" and _backend() in ("", "glfw") and not has_display():
        raise RenderingUnavailable(
            f"render_mode='rgb_array' has no OpenGL backend: {_backend_text()}, which needs a display, "
            f"and DISPLAY is not set. On a headless machine {HEADLESS_HINT} (or before mujoco is imported)."
        )


def render_size(width: Any, height: Any) -> tuple[int, int]:
    """The frame size (width, height) [px] as ints, each a whole number >= 1: checked when the env
    is made, whatever its render mode, not at the first frame."""
    return check_whole("width", width), check_whole("height", height)


def _check_glfw_monitor() -> None:
    """A display is announced: make sure GLFW can open it (a failed ``glfwInit`` only warns, but
    the viewer would then assert on the missing monitor and abort the process)."""
    import glfw

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ready = bool(glfw.init()) and bool(glfw.get_primary_monitor())
    if not ready:
        why = "; ".join(str(w.message) for w in caught) or "GLFW found no monitor"
        raise RenderingUnavailable(
            f"render_mode='human' cannot open a window on the display ({_display_names()}): {why}. "
            "Check that the display server runs (or use xvfb-run), or render offscreen with "
            "render_mode='rgb_array' and MUJOCO_GL=egl (or osmesa)."
        )


def place_for_frame(model: Any, data: Any, target_mocap: int, trajectory: Any) -> None:
    """Put the target marker (mocap body ``target_mocap``) on ``trajectory``'s desired point at
    ``data.time``, in front of the arm, and place every body and the camera for a frame:
    ``mj_kinematics`` moves the bodies, ``mj_camlight`` the cameras (else they stay where the last
    ``mj_forward`` left them, at the world's origin in a fresh ``MjData``)."""
    import mujoco

    x_d = trajectory.sample(float(data.time))[0]
    data.mocap_pos[target_mocap] = (x_d[0], -0.04, x_d[1])
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)


class CheckedRenderer:
    """Gymnasium's ``MujocoRenderer`` of ``camera_name`` at ``width`` x ``height`` pixels, made on
    the first ``render`` after the checks above; an error while the first frame creates the OpenGL
    context becomes ``RenderingUnavailable`` naming the backend, and the next call tries again."""

    def __init__(self, model: Any, data: Any, camera_name: str, width: int, height: int) -> None:
        # The XML's offscreen buffer is 640 x 480: grow it to the frame (never shrink it), as
        # Gymnasium's MuJoCo envs do, or a larger frame is drawn only in its lower-left corner.
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self._args = (model, data)
        self._camera = {"camera_name": camera_name, "width": width, "height": height}
        self._renderer: Any = None
        self._ready = False

    def render(self, render_mode: RenderMode) -> Any:
        if self._ready:
            return self._renderer.render(render_mode)
        check_render_mode(render_mode)
        if render_mode == "human":
            _check_glfw_monitor()
        from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

        self._renderer = MujocoRenderer(*self._args, **self._camera)
        try:
            frame = self._renderer.render(render_mode)
        except Exception as error:  # GLFW, EGL, OSMesa, PyOpenGL and MuJoCo each raise their own type
            self.close()
            if "framebuffer is not complete" in str(error):  # the backend works; the frame is too large for it
                width, height = self._camera["width"], self._camera["height"]
                raise RenderingUnavailable(
                    f"render_mode={render_mode!r}: the OpenGL backend ({_backend_text()}) has no framebuffer of "
                    f"width={width} x height={height} pixels ({type(error).__name__}: {error}); a smaller frame "
                    "renders (16384 pixels a side is a common limit)"
                ) from error
            raise RenderingUnavailable(
                f"render_mode={render_mode!r}: the OpenGL backend failed ({_backend_text()}; "
                f"{_display_names()}): {type(error).__name__}: {str(error).rstrip('.')}. Without a working display, "
                f"{HEADLESS_HINT}; osmesa needs the OSMesa library (Debian: libosmesa6)."
            ) from error
        self._ready = True
        return frame

    def close(self) -> None:
        if self._renderer is not None:
            with contextlib.suppress(Exception):  # a renderer whose context never came up
                self._renderer.close()
        self._renderer, self._ready = None, False

    def __getstate__(self) -> dict[str, Any]:
        """Without the OpenGL context (not picklable): a copy makes its own at its first frame."""
        return {**self.__dict__, "_renderer": None, "_ready": False}
