"""The lab report's figures (and one comparison figure), each function writing one PNG atomically.

| file | reproduces | data |
|------|------------|------|
| b1_joint_angles.png | seed Fig. 2 (B1): q(t) of the via-point spline q_a -> q_b -> q_c | the spline itself |
| b2c_move.png | B2c: tau, q and q_d of the spline-PD move 0 -> (0.096, 0.967, -1.061) | plant run |
| c1_circle.png | seed Figs. 3-8 (C3): tau, q, x & x_d, e, alpha, x-y plane over one C1 circle, OSC | env run |
| c4_beta.png | seed Fig. 9 (C4): beta and beta-dot of the blend profile | the profile |
| c3_kp_sweep.png | C3 "how does the error change with kp": RMS / max error vs a factor on kp | env runs |
| comparison.png | all evaluated controllers on one scenario: x-y paths and position error | env runs |

Plotting only: the closed-loop runs are made by ``train.evaluation.episodes`` and
``train.evaluation.figure_runs`` and passed in.
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.transforms import ScaledTranslation

from puma_env.files import atomic_write_bytes
from puma_env.trajectories import APPROACH_CONFIGURATION, B1_POINTS, B1_TIMES, BlendProfile, via_point_spline
from train.evaluation.scenarios import Scenario
from train.evaluation.scorecard import EpisodeLog

JOINT_COLORS = ("tab:blue", "tab:orange", "tab:green")
TAB20 = colormaps["tab20"].colors
LINE_STYLES = ("-", "--", ":", "-.")
DPI = 110


@dataclass(frozen=True, eq=False)
class JointMoveLog:
    """A joint-space run on the plant (B2c): n samples at the control rate, the reset state first."""

    t: np.ndarray  # (n,) s
    q: np.ndarray  # (n, 3) rad
    q_desired: np.ndarray  # (n, 3) rad
    torque: np.ndarray  # (n, 3) Nm, applied from t[k] to t[k+1]
    move_duration: float  # s, t_f of the spline


@dataclass(frozen=True)
class SweepPoint:
    """One closed-loop run of the kp sweep."""

    scale: float  # s: kp = s * kp_seed, kv = sqrt(s) * kv_seed
    rms_mm: float
    max_mm: float
    saturated_fraction: float
    terminated: bool
    steps: int


@dataclass(frozen=True)
class KpSweep:
    """C3's sweep: per (scenario, controller) the runs over the scales; kp, kv: the seed's gains."""

    kp: tuple[float, ...]
    kv: tuple[float, ...]
    results: Mapping[tuple[str, str], Sequence[SweepPoint]]


def _save(fig: Figure, path: str | Path) -> Path:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI)
    return atomic_write_bytes(path, buffer.getvalue())


def b1_joint_angles(path: str | Path) -> Path:
    """Seed Fig. 2: the B1 via-point spline through q_a (0 s), q_b (2.5 s), q_c (5 s)."""
    spline = via_point_spline(B1_POINTS, B1_TIMES)
    t = np.linspace(0.0, spline.duration, 501)
    q, dq, _ = spline.sample(t)
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax_q, ax_dq = fig.subplots(2, 1, sharex=True)
    points = np.asarray(B1_POINTS)
    for j in range(3):
        ax_q.plot(t, q[:, j], color=JOINT_COLORS[j], label=f"$q_{j + 1}$")
        ax_q.plot(B1_TIMES, points[:, j], "o", color=JOINT_COLORS[j], ms=5)
        ax_dq.plot(t, dq[:, j], color=JOINT_COLORS[j], label=rf"$\dot q_{j + 1}$")
    for tv, name in zip(B1_TIMES, ("$q_a$", "$q_b$", "$q_c$"), strict=True):
        ax_q.axvline(tv, color="0.8", lw=0.8, zorder=0)
        ax_q.annotate(name, (tv, 1.02), xycoords=("data", "axes fraction"), ha="center", fontsize=9)
    ax_q.set_ylabel("joint angle q [rad]")
    ax_q.set_yticks(np.arange(-2, 3) * math.pi / 4, [r"$-\pi/2$", r"$-\pi/4$", "0", r"$\pi/4$", r"$\pi/2$"])
    ax_dq.set_ylabel(r"joint velocity $\dot q$ [rad/s]")
    ax_dq.set_xlabel("time t [s]")
    for ax in (ax_q, ax_dq):
        ax.grid(alpha=0.3)
        ax.legend(loc="lower left", fontsize=8)
    fig.suptitle("Seed Fig. 2 (B1): joint configuration q over time, cubic splines via $q_b$ at 2.5 s")
    return _save(fig, path)


def b2c_move(log: JointMoveLog, path: str | Path) -> Path:
    """B2c: torque, q and q_d, and q - q_d of the spline-PD move from zero to the approach configuration."""
    fig = Figure(figsize=(8, 8), layout="constrained")
    ax_tau, ax_q, ax_e = fig.subplots(3, 1, sharex=True, height_ratios=(1.2, 1.2, 0.8))
    for j in range(3):
        color = JOINT_COLORS[j]
        ax_tau.step(log.t, log.torque[:, j], where="post", color=color, label=rf"$\tau_{j + 1}$")
        ax_q.plot(log.t, log.q[:, j], color=color, lw=2.5, alpha=0.5, label=f"$q_{j + 1}$")
        ax_e.plot(log.t, 1e3 * (log.q[:, j] - log.q_desired[:, j]), color=color, label=f"joint {j + 1}")
    for j in range(3):
        ax_q.plot(log.t, log.q_desired[:, j], "--", color="k", lw=0.9, label="$q_d$" if j == 0 else None)
    for ax in (ax_tau, ax_q, ax_e):
        ax.axvline(log.move_duration, color="0.5", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    ax_tau.annotate(
        f" $t_f$ = {log.move_duration:.2f} s: hold", (log.move_duration, 0.95), xycoords=("data", "axes fraction"),
        fontsize=8, va="top",
    )  # fmt: skip
    ax_tau.set_ylabel(r"applied torque $\tau$ [Nm]")
    ax_tau.legend(loc="center right", fontsize=8)
    ax_q.set_ylabel("joint angle [rad]")
    ax_q.legend(loc="upper left", fontsize=8, ncol=4)
    ax_e.set_ylabel("q − $q_d$ [mrad]")
    ax_e.set_xlabel("time t [s]")
    ax_e.legend(loc="lower right", fontsize=8, ncol=3)
    final = np.abs(log.q[-1] - log.q_desired[-1]).max() * 1e3
    goal = ", ".join(f"{v:g}" for v in APPROACH_CONFIGURATION)
    fig.suptitle(
        f"B2c: spline-PD move q = 0 → $q_d$ = ({goal}) rad on the plant\n"
        f"min-duration cubic, PD + gravity compensation at 100 Hz; final |q − $q_d$| = {final:.2f} mrad"
    )
    return _save(fig, path)


def c1_circle(log: EpisodeLog, path: str | Path) -> Path:
    """Seed Figs. 3-8 over one C1 circle: tau, q, x & x_d, e = x - x_d, alpha, the x-y plane."""
    t = log.t
    fig = Figure(figsize=(13, 8.5), layout="constrained")
    axes = fig.subplots(2, 3)
    ax_tau, ax_q, ax_x = axes[0]
    ax_e, ax_alpha, ax_xy = axes[1]
    for j in range(3):
        ax_tau.plot(t, log.torque[:, j], color=JOINT_COLORS[j], label=rf"$\tau_{j + 1}$")
        ax_q.plot(t, log.q[:, j], color=JOINT_COLORS[j], label=f"$q_{j + 1}$")
        sat = log.saturated[:, j]
        if sat.any():
            ax_tau.plot(t[sat], log.torque[sat, j], "x", color="k", ms=5, label=f"joint {j + 1} at its limit")
    ax_tau.set(title=r"Fig. 4: torque $\tau$", ylabel="applied torque [Nm]")
    ax_q.set(title="joint angles q", ylabel="q [rad]")
    for k, name in enumerate(("x", "y")):
        ax_x.plot(t, log.x[:, k], color=JOINT_COLORS[k], label=f"{name} (actual)")
    for k in range(2):
        ax_x.plot(t, log.x_desired[:, k], "--", color="k", lw=0.9, label="$x_d$, $y_d$ (desired)" if k == 0 else None)
    ax_x.set(title="Fig. 6: position x and desired $x_d$", ylabel="task position [m]")
    ax_x.legend(fontsize=8)
    e = log.x - log.x_desired
    e_alpha = (e[:, 2] + math.pi) % (2 * math.pi) - math.pi
    ax_e.plot(t, 1e3 * e[:, 0], color=JOINT_COLORS[0], label="$e_x$ [mm]")
    ax_e.plot(t, 1e3 * e[:, 1], color=JOINT_COLORS[1], label="$e_y$ [mm]")
    ax_e.plot(t, 1e3 * e_alpha, color=JOINT_COLORS[2], label=r"$e_\alpha$ [mrad]")
    ax_e.set(title="Fig. 3: error $e = x - x_d$", ylabel="error [mm, mrad]")
    ax_alpha.plot(t, 1e3 * log.x[:, 2], color="tab:purple", label=r"$\alpha$")
    ax_alpha.plot(t, 1e3 * log.x_desired[:, 2], "--", color="k", lw=0.9, label=r"$\alpha_d$")
    ax_alpha.set(title=r"Fig. 5: tool angle $\alpha = \theta + \pi/2$ (seed's $\theta$)", ylabel=r"$\alpha$ [mrad]")
    for ax in (ax_tau, ax_q, ax_e, ax_alpha):
        ax.legend(fontsize=8, loc="best")
    for ax in (ax_tau, ax_q, ax_x, ax_e, ax_alpha):
        ax.set_xlabel("time t [s]")
        ax.grid(alpha=0.3)
    ax_xy.plot(log.x_desired[:, 0], log.x_desired[:, 1], "--", color="k", lw=1.5, label="desired $x_d$")
    ax_xy.plot(log.x[:, 0], log.x[:, 1], color="tab:red", lw=1, label="actual x")
    ax_xy.plot(*log.x_desired[0, :2], "ko", ms=4)
    ax_xy.set(title="Figs. 7-8: x and $x_d$ in the plane", xlabel="x [m]", ylabel="y [m]", aspect="equal")
    ax_xy.legend(fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 0.12))
    ax_xy.grid(alpha=0.3)
    _zoom_start(ax_xy, [log], styles=[("tab:red", "-")])
    rms = 1e3 * math.sqrt(float(np.mean(log.position_error**2)))
    fig.suptitle(
        f"Seed Figs. 3-8 (C3): one C1 circle with {log.controller} (seed gains, 100 Hz), scenario "
        f"{log.scenario}, seed {log.seed}: position RMS {rms:.2f} mm, max {1e3 * log.position_error.max():.2f} mm"
    )
    return _save(fig, path)


def line_styles(count: int) -> list[tuple[str, str | tuple[float, tuple[float, ...]]]]:
    """A (colour, line style) per controller of a figure, no two alike: matplotlib's ten colours C0-C9
    solid for the first ten, then the ten lighter ones of tab20 dashed, the ten again dotted, the
    lighter ones dash-dotted, and beyond 40 a dash pattern of its own for each ten."""
    light = TAB20[1::2]  # tab20's other ten are C0-C9 (tab10)
    styles: list[tuple[str, str | tuple[float, tuple[float, ...]]]] = []
    for k in range(count):
        group, index = divmod(k, 10)
        color = f"C{index}" if group % 2 == 0 else to_hex(light[index])
        style = LINE_STYLES[group] if group < len(LINE_STYLES) else (0.0, (2.0 + group, 1.5, 1.0, 1.5))
        styles.append((color, style))
    return styles


def _inset_place(ax) -> tuple[float, float, float, float]:
    """Where the zoom goes, in axes fraction: inside the axes where it covers the fewest points of the
    paths (the centre first: inside C1's circle), or above the axes where they are flat (a wide path
    such as a word: an inset inside them would be small and on the letters)."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    height_per_width = (y1 - y0) / (x1 - x0)  # the axes' box, their aspect being equal
    if height_per_width < 0.6:
        side = 0.22  # of the axes' width; 0.08 of it between them for the inset's tick labels
        return (0.39, 1.0 + 0.08 / height_per_width, side, side / height_per_width)
    points = np.vstack([ax.transLimits.transform(line.get_xydata()) for line in ax.lines])  # [axes fraction]
    places = ((0.3, 0.4, 0.4, 0.4), (0.04, 0.46, 0.4, 0.4), (0.56, 0.46, 0.4, 0.4), (0.04, 0.04, 0.4, 0.4),
              (0.56, 0.04, 0.4, 0.4))  # fmt: skip

    def covered(place: tuple[float, float, float, float]) -> int:
        left, bottom, width, height = place
        inside_x = (points[:, 0] >= left - 0.02) & (points[:, 0] <= left + width + 0.02)
        inside_y = (points[:, 1] >= bottom - 0.13) & (points[:, 1] <= bottom + height + 0.02)  # + its labels
        return int(np.count_nonzero(inside_x & inside_y))

    return min(places, key=covered)  # the first of the least covered


def _keep_both_spans(ax, least: float = 0.15) -> None:
    """Limits whose shorter side is at least ``least`` of the longer: a straight path (a line) left
    the equal-aspect panel without height, its tick labels on one another."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    span = least * max(x1 - x0, y1 - y0)
    if y1 - y0 < span:
        ax.set_ylim((y0 + y1 - span) / 2, (y0 + y1 + span) / 2)
    if x1 - x0 < span:
        ax.set_xlim((x0 + x1 - span) / 2, (x0 + x1 + span) / 2)


def _zoom_start(ax, logs: Sequence[EpisodeLog], styles: Sequence[tuple[str, object]], half_width: float = 0.01) -> None:
    """An inset magnifying +-half_width [m] around the start point, where the errors are largest."""
    x0, y0 = logs[0].x_desired[0, :2]
    place = _inset_place(ax)
    inset = ax.inset_axes(place)
    if place[1] > 1.0:  # above the axes: their title above the inset's, a gap below the figure's
        ax.set_title(ax.get_title(), y=place[1] + place[3], pad=26)
        ax.figure.get_layout_engine().set(h_pad=0.1)  # [inch]; the default left the two titles touching
    inset.plot(logs[0].x_desired[:, 0], logs[0].x_desired[:, 1], "--", color="k", lw=1.2)
    for log, (color, style) in zip(logs, styles, strict=True):
        inset.plot(log.x[:, 0], log.x[:, 1], color=color, ls=style, lw=0.9)
    inset.set_xlim(x0 - half_width, x0 + half_width)
    inset.set_ylim(y0 - half_width, y0 + half_width)
    inset.set_aspect("equal")
    inset.tick_params(labelsize=6)
    # One tick per axis, at the multiple of half_width nearest the start (inside the window): ticks at
    # the inset's edges put their labels on the paths around it.
    inset.set_xticks([round(round(float(x0) / half_width) * half_width, 6)])
    inset.set_yticks([round(round(float(y0) / half_width) * half_width, 6)])
    title = f"zoom: the start, ±{1e3 * half_width:g} mm"
    if place[1] > 1.0:  # above the axes: raised clear of the inset's frame
        inset.set_title(title, fontsize=7, pad=10, bbox={"facecolor": "white", "edgecolor": "none", "pad": 1.0})
    else:  # inside: below its tick label, where the place was chosen clear of the paths (above is a circle's top)
        inset.set_xlabel(title, fontsize=7, labelpad=1)
    ax.indicate_inset_zoom(inset, edgecolor="0.4")


def _drop_below_the_x_label(fig: Figure, ax, legend) -> float | None:
    """How far [inch] below the axes a legend hung under them must go to clear their x label, drawing
    the figure to measure it; None where it is clear (0.12 axes heights below short axes, a flat
    path's, is not). A drop in inches stays clear when the layout makes room for the legend."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    label = ax.xaxis.get_tightbbox(renderer)  # the ticks, their labels and the x label [px]
    if label is None or not legend.get_window_extent(renderer).overlaps(label):
        return None
    return (ax.get_window_extent(renderer).y0 - label.y0) / fig.dpi + 0.06


def c4_beta(path: str | Path, profile: BlendProfile | None = None) -> Path:
    """Seed Fig. 9: beta(t) and beta-dot(t) of the C4 parabolic-blend profile."""
    profile = BlendProfile() if profile is None else profile
    t = np.linspace(0.0, profile.duration, 2001)
    beta, rate = profile.beta(t), profile.beta_dot(t)
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax_b, ax_r = fig.subplots(2, 1, sharex=True)
    ax_b.plot(t, beta / math.pi, color="tab:blue")
    ax_b.set_ylabel(r"path angle $\beta$ [$\pi$ rad]")
    ax_r.plot(t, rate, color="tab:red")
    ax_r.set_ylabel(r"path rate $\dot\beta$ [rad/s]")
    ax_r.set_xlabel("time t [s]")
    tb, total = profile.blend_time, profile.duration
    for ax in (ax_b, ax_r):
        for edge in (tb, total - tb):
            ax.axvline(edge, color="0.6", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    phases = ((0, tb, "accelerate", 0.92), (tb, total - tb, "cruise", 0.92), (total - tb, total, "decelerate", 0.08))
    for x0, x1, label, height in phases:
        ax_b.annotate(label, ((x0 + x1) / 2, height), xycoords=("data", "axes fraction"), ha="center", fontsize=9)
    ax_r.axhline(profile.max_rate, color="0.6", lw=0.8, ls="--")
    ax_r.annotate(
        rf"$\dot\beta_{{max}} = 2\pi/5$ = {profile.max_rate:.3f} rad/s", (total / 2, profile.max_rate),
        xytext=(0, -4), textcoords="offset points", fontsize=8, va="top", ha="center",
    )  # fmt: skip
    fig.suptitle(
        rf"Seed Fig. 9 (C4): $\beta$ and $\dot\beta$ of {profile.turns:g} blended circles, "
        rf"$|\ddot\beta| \leq 2\pi/25$ rad/s², blends of {tb:g} s"
    )
    return _save(fig, path)


def c3_kp_sweep(sweep: KpSweep, path: str | Path) -> Path:
    """C3: RMS and max position error against a factor s on the seed's kp (kv scaled by sqrt(s)),
    one panel per scenario; a run the env terminated (error > 0.3 m) is marked and labelled."""
    scenarios = list(dict.fromkeys(scenario for scenario, _ in sweep.results))
    fig = Figure(figsize=(6.5 * len(scenarios), 5.5), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(scenarios), sharey=True))
    colors = {"osc": "tab:blue", "osc_friction": "tab:green"}
    for ax, scenario in zip(axes, scenarios, strict=True):
        notes: list[str] = []
        for (name_scenario, name), points in sweep.results.items():
            if name_scenario != scenario:
                continue
            color = colors.get(name, "tab:red")
            scales = np.array([p.scale for p in points])
            ax.plot(scales, [p.rms_mm for p in points], "o-", color=color, label=f"{name}: RMS")
            ax.plot(scales, [p.max_mm for p in points], "s--", color=color, alpha=0.6, label=f"{name}: max")
            ended = [p for p in points if p.terminated]
            ax.plot([p.scale for p in ended], [p.max_mm for p in ended], "x", color="k", ms=10, mew=2)
            if ended:
                notes.append(f"{name} " + ", ".join(f"×{p.scale:g} (step {p.steps})" for p in ended))
            if name == "osc":
                ref = min(points, key=lambda p: abs(math.log(p.scale)))  # the point nearest s = 1
                ideal = ref.rms_mm * ref.scale / scales  # error proportional to 1/kp
                ax.plot(scales, ideal, ":", color="0.5", lw=1, label=f"∝ 1/kp (through osc at s = {ref.scale:g})")
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xticks(scales, [f"×{v:g}" for v in scales])
        ax.set_xlabel("factor s on the seed's kp (kv × √s: same damping ratio)")
        ended_text = "; ".join(notes) if notes else "none"
        ax.set_title(f"scenario {scenario}\nterminated (×): {ended_text}", fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="upper left")
    axes[0].set_ylabel("position error [mm] (log)")
    kp = "/".join(f"{v:g}" for v in sweep.kp)
    kv = "/".join(f"{v:g}" for v in sweep.kv)
    fig.suptitle(
        f"C3: how the error changes with kp (OSC, 100 Hz control); s = 1 is the seed's Table 3: kp = {kp}, "
        f"kv = {kv}\n× = ended by the env at an error > 0.3 m: the 100 Hz sampled loop went unstable"
    )
    return _save(fig, path)


def comparison(logs: Sequence[EpisodeLog], scenario: Scenario, path: str | Path) -> Path:
    """All controllers on one scenario: x-y paths against the desired one, error over time (log)."""
    if not logs:
        raise ValueError("comparison needs at least one episode log")
    # Measured on a draft: a figure drawn once is laid out anew, slightly otherwise, when saved.
    drop = _drop_below_the_x_label(*_comparison_figure(logs, scenario))
    return _save(_comparison_figure(logs, scenario, drop)[0], path)


def _comparison_figure(logs: Sequence[EpisodeLog], scenario: Scenario, legend_drop: float | None = None):
    """The comparison figure, its path axes and their legend, hung 0.12 axes heights below them or
    ``legend_drop`` [inch] below them."""
    fig = Figure(figsize=(13, 5.5), layout="constrained")
    ax_xy, ax_e = fig.subplots(1, 2, width_ratios=(1, 1.4))
    desired = logs[0].x_desired
    ax_xy.plot(desired[:, 0], desired[:, 1], "--", color="k", lw=1.5, label="desired", zorder=5)
    styles = line_styles(len(logs))
    for log, (color, style) in zip(logs, styles, strict=True):
        rms = 1e3 * math.sqrt(float(np.mean(log.position_error**2)))
        label = f"{log.controller} (RMS {rms:.3g} mm)" + (" terminated" if log.terminated else "")
        ax_xy.plot(log.x[:, 0], log.x[:, 1], color=color, ls=style, lw=1, label=label)
        error = np.maximum(1e3 * log.position_error, 1e-4)
        ax_e.semilogy(log.t, error, color=color, ls=style, lw=0.9, label=log.controller)
    ax_xy.set(xlabel="x [m]", ylabel="y [m]", aspect="equal", title="tool-tip path in the x-y plane")
    # Below the axes: the path stays clear.
    if legend_drop is None:
        legend = ax_xy.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2)
    else:
        below = ax_xy.transAxes + ScaledTranslation(0.0, -legend_drop, fig.dpi_scale_trans)
        legend = ax_xy.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, 0.0), bbox_transform=below, ncol=2)
    ax_xy.grid(alpha=0.3)
    _keep_both_spans(ax_xy)
    _zoom_start(ax_xy, logs, styles)
    lines = "colours" if all(style == "-" for _, style in styles) else "colours and line styles"
    ax_e.set(
        xlabel="time t [s]",
        ylabel="position error |x − $x_d$| [mm] (log)",
        title=f"position error over time ({lines} as in the legend on the left)",
    )
    ax_e.grid(alpha=0.3, which="both")
    fig.suptitle(f"Controllers compared on '{scenario.name}': {scenario.description} (seed {logs[0].seed})")
    return fig, ax_xy, legend
