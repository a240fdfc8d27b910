"""A picture of the two frames: the arm at q = 0 and at the lab's approach configuration.

``python -m puma_env.drawing docs/frames.png`` writes the figure of the lab's page
(``docs/lab.md``, The two frames). Needs the optional ``plot`` extra (matplotlib); it is imported
inside :func:`draw_frames` so that the package itself does not depend on it.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from puma_env.files import atomic_write
from puma_env.kinematics import forward, forward_dh
from puma_env.model import LinkLengths, default_link_lengths

if TYPE_CHECKING:
    from matplotlib.axes import Axes

Q_ZERO = (0.0, 0.0, 0.0)
Q_APPROACH = (0.096, 0.967, -1.061)  # the lab's B2c goal, next to the C1 circle's start
C1_CENTRE, C1_RADIUS = (0.6, 0.35), 0.2

_LINK, _TOOL, _JOINT, _TIP = "#bf8c40", "#5980bf", "#40404d", "#d01c1c"
_TASK, _DH = "#1f6fb4", "#b43c8c"
_AXIS_LEN = 0.17


def _chain_points(q: np.ndarray, lengths: LinkLengths) -> np.ndarray:
    """Shoulder, elbow, wrist and tool tip (x, y) in the task frame, shape (4, 2).

    The elbow and wrist are the tips of the chain cut short (later lengths set to zero), so the
    picture uses the package's own forward kinematics rather than a second copy of it.
    """
    l1, l2, l3 = lengths
    cut = [(0.0, 0.0, 0.0), (l1, 0.0, 0.0), (l1, l2, 0.0), (l1, l2, l3)]
    return np.array([forward(q, c)[:2] for c in cut])


def _arrow(ax: Axes, start: np.ndarray, vec: np.ndarray, color: str, dashed: bool = False) -> None:
    ax.annotate(
        "",
        xy=start + vec,
        xytext=start,
        arrowprops={
            "arrowstyle": "-|>",
            "color": color,
            "lw": 2.2,
            "mutation_scale": 16,
            "ls": "--" if dashed else "-",
        },
        zorder=6,
    )


def _draw_frames_at_base(ax: Axes) -> None:
    """Task frame (x forward, y up) and the seed's DH frame (same x, y down) at the shoulder."""
    origin = np.zeros(2)
    _arrow(ax, origin, np.array([_AXIS_LEN, 0.0]), _TASK)
    _arrow(ax, origin, np.array([0.0, _AXIS_LEN]), _TASK)
    _arrow(ax, origin, np.array([0.0, -_AXIS_LEN]), _DH, dashed=True)
    text = {"fontsize": 10, "ha": "center", "va": "center", "zorder": 7}
    ax.text(0.0, _AXIS_LEN + 0.035, r"$y_{\mathrm{task}}$ (up)", color=_TASK, **text)
    ax.text(0.0, -_AXIS_LEN - 0.035, r"$y_{\mathrm{DH}}$ (down)", color=_DH, **text)
    ax.text(
        _AXIS_LEN + 0.02,
        0.04,
        r"$x_{\mathrm{task}} = x_{\mathrm{DH}}$",
        color=_TASK,
        **(text | {"ha": "left"}),
    )
    # Positive joint angles turn the links clockwise as drawn (hinges about world +y).
    r = 0.09
    ax.annotate(
        "",
        xy=(r * np.cos(np.pi - 0.7), r * np.sin(np.pi - 0.7)),
        xytext=(r * np.cos(np.pi + 0.7), r * np.sin(np.pi + 0.7)),
        arrowprops={"arrowstyle": "->", "color": _JOINT, "connectionstyle": "arc3,rad=-0.4"},
    )
    ax.text(-0.13, 0.0, "q > 0\nturns\nclockwise", fontsize=8, color=_JOINT, ha="right", va="center")


def _draw_arm(ax: Axes, q: np.ndarray, lengths: LinkLengths, title: str, alpha_example: bool) -> None:
    from matplotlib.patches import Arc, Rectangle

    pts = _chain_points(q, lengths)
    x, y, alpha = forward(q, lengths)
    x_dh, y_dh, theta = forward_dh(q, lengths)

    ax.add_patch(Rectangle((-0.05, -0.42), 0.10, 0.36, color="#d9d9de", zorder=0))
    ax.plot(pts[:3, 0], pts[:3, 1], color=_LINK, lw=7, solid_capstyle="round", zorder=2)
    ax.plot(pts[2:, 0], pts[2:, 1], color=_TOOL, lw=4, solid_capstyle="round", zorder=2)
    label_offsets = ((0.06, 0.05), (0.0, -0.065), (0.065, -0.03))
    for point, name, offset in zip(pts[:3], ("q1", "q2", "q3"), label_offsets, strict=True):
        ax.plot(*point, "o", ms=12, color=_JOINT, zorder=3)
        ax.text(point[0] + offset[0], point[1] + offset[1], name, fontsize=10, ha="center", va="center")
    ax.plot(x, y, "o", ms=9, color=_TIP, zorder=5)
    ax.annotate(
        "tool tip",
        xy=(x, y),
        xytext=(x - 0.24, y + 0.1),
        fontsize=10,
        color=_TIP,
        arrowprops={"arrowstyle": "->", "color": _TIP},
    )

    # alpha: from "tool upright" (task y), clockwise positive; theta: from x_DH, the DH sense.
    wrist = pts[2]
    ax.plot([wrist[0], wrist[0]], [wrist[1], wrist[1] + 0.24], ls=":", color=_TASK, lw=1.3, zorder=1)
    ax.text(wrist[0], wrist[1] + 0.25, r"$\alpha = 0$", color=_TASK, fontsize=9, ha="center", va="bottom")
    ax.plot([wrist[0], wrist[0] + 0.11], [wrist[1], wrist[1]], ls=":", color=_DH, lw=1.3, zorder=1)
    tool_deg = float(np.degrees(np.pi / 2 - alpha))  # matplotlib measures counter-clockwise from +x
    ax.add_patch(Arc(wrist, 0.14, 0.14, theta1=min(0, tool_deg), theta2=max(0, tool_deg), color=_DH, lw=1.3))
    ax.text(wrist[0] + 0.075, wrist[1] + 0.06, r"$\theta$", color=_DH, fontsize=11)
    if alpha_example:
        # Both pictured configurations hold the tool upright (alpha ~ 0): a ghost tool shows the sign.
        ghost = 0.6
        end = wrist + lengths.l3 * np.array([np.sin(alpha + ghost), np.cos(alpha + ghost)])
        ax.plot([wrist[0], end[0]], [wrist[1], end[1]], color=_TOOL, lw=3, alpha=0.3, ls="--")
        ax.add_patch(Arc(wrist, 0.26, 0.26, theta1=tool_deg - np.degrees(ghost), theta2=tool_deg, color=_TASK))
        ax.text(
            end[0] + 0.01,
            end[1] + 0.04,
            r"$\alpha > 0$: tool turned" + "\nclockwise",
            color=_TASK,
            fontsize=8,
        )

    info = "\n".join(
        [
            f"q = ({q[0]:+.3f}, {q[1]:+.3f}, {q[2]:+.3f}) rad",
            f"tip, task frame: (x, y) = ({x:.4f}, {y:.4f}) m",
            f"tip, DH frame: (x, y) = ({x_dh:.4f}, {y_dh:.4f}) m",
            rf"$\alpha$ = q1 + q2 + q3 = {alpha:+.3f} rad",
            rf"$\theta$ = $\alpha - \pi/2$ = {theta:+.3f} rad",
        ]
    )
    ax.text(
        0.98,
        0.02,
        info,
        transform=ax.transAxes,
        fontsize=9,
        ha="right",
        va="bottom",
        family="monospace",
        bbox={"boxstyle": "round,pad=0.4", "fc": "white", "ec": "#b3b3b3"},
    )

    _draw_frames_at_base(ax)
    ax.set_title(title, fontsize=11)
    ax.set_aspect("equal")
    ax.set_xlim(-0.36, 1.06)
    ax.set_ylim(-0.45, 0.86)
    ax.grid(alpha=0.25)
    ax.set_xlabel("x [m] (forward, both frames)")
    ax.set_ylabel(r"task y [m] (up) $= -y_{\mathrm{DH}}$")


def draw_frames(path: str | os.PathLike[str], lengths: LinkLengths | None = None) -> Path:
    """Draw the arm at q = 0 and at q = (0.096, 0.967, -1.061) with both frames; write a PNG.

    The file is written atomically (a temporary file in the same folder, then ``os.replace``).
    Returns the path written.
    """
    # The Agg canvas directly, not pyplot: headless, and the caller's pyplot backend is left alone.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    path = Path(path)
    lengths = default_link_lengths() if lengths is None else LinkLengths(*lengths)
    fig = Figure(figsize=(12.5, 6.6), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2)
    _draw_arm(left, np.array(Q_ZERO), lengths, "zero configuration: tip at (L1, L2 + L3)", True)
    _draw_arm(right, np.array(Q_APPROACH), lengths, "the lab's approach configuration (B2c), elbow 'down'", False)
    right.add_patch(Circle(C1_CENTRE, C1_RADIUS, fill=False, ls="--", color="#33994d", lw=1.2, zorder=1))
    right.plot(C1_CENTRE[0] + C1_RADIUS, C1_CENTRE[1], "s", color="#33994d", ms=6, zorder=1)
    right.text(
        C1_CENTRE[0],
        C1_CENTRE[1] + C1_RADIUS + 0.03,
        "C1 circle, start (0.8, 0.35)",
        color="#33994d",
        ha="center",
        fontsize=9,
    )
    fig.suptitle(
        rf"Task frame (x forward, y up, $\alpha$ = q1 + q2 + q3, 0 = tool upright) and the seed's DH frame"
        rf" (x forward, y down, $\theta$ = q1 + q2 + q3 $- \pi/2$):"
        "\n"
        rf"$x_{{\mathrm{{task}}}} = x_{{\mathrm{{DH}}}}$,  $y_{{\mathrm{{task}}}} = -y_{{\mathrm{{DH}}}}$,  "
        rf"$\alpha = \theta + \pi/2$,  "
        rf"$J_{{\mathrm{{task}}}} = \mathrm{{diag}}(1, -1, 1)\, J_{{\mathrm{{DH}}}}$;"
        rf"  L = ({lengths.l1}, {lengths.l2}, {lengths.l3}) m",
        fontsize=11,
    )

    return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"))


def render_start_frame(path: str | os.PathLike[str], trajectory: str = "blended_circles") -> Path:
    """Render ``PumaTrack-v0`` (rgb_array, the fixed side camera) at the start of an episode: the
    arm on the trajectory's first point, the desired path drawn and the target marked. Needs an
    OpenGL backend (``MUJOCO_GL=egl`` on a headless machine)."""
    import gymnasium as gym
    from matplotlib.image import imsave

    from puma_env import ENV_ID

    env = gym.make(ENV_ID, trajectory=trajectory, render_mode="rgb_array")
    try:
        env.reset(seed=0)
        frame = env.render()
    finally:
        env.close()
    return atomic_write(Path(path), lambda tmp: imsave(tmp, frame, format="png"))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("path", nargs="?", default="docs/frames.png", help="PNG to write")
    parser.add_argument(
        "--render", action="store_true", help="write a rendered env frame (MuJoCo camera) instead of the frames figure"
    )
    args = parser.parse_args(argv)
    print(render_start_frame(args.path) if args.render else draw_frames(args.path))


if __name__ == "__main__":
    main()
