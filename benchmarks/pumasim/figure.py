"""The replay figure: q(t) of the log, of the default plant and of the pumasim plant."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from benchmarks.pumasim.log import load_log
from benchmarks.pumasim.replay import RISE_DURATION, Law, replay
from puma_env.files import atomic_write
from puma_env.model import Plant, load_model


def draw_replay(path: str | os.PathLike[str]) -> Path:
    """Each plant runs the log's law with its own gravity model, from the log's start state."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    log = load_log()
    k, h = log.step_index, log.control_period
    runs = {}
    for plant, label in ((Plant.DEFAULT, "default plant"), (Plant.PUMASIM, 'plant="pumasim"')):
        model = load_model(plant=plant)
        runs[label] = replay(model, Law(model))
    before = 25
    t_log = (np.arange(-before, len(runs[label].time) + 1)) * h
    q_log = log.q[k - before : k + len(runs[label].time) + 1]
    fig = Figure(figsize=(9, 6.5), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 2, sharex=True, width_ratios=(3, 2))
    styles = {"default plant": ("tab:orange", "--"), 'plant="pumasim"': ("tab:blue", "-")}
    for j in range(3):
        ax, err = axes[j, 0], axes[j, 1]
        ax.plot(t_log, q_log[:, j], color="black", lw=3, alpha=0.35, label="course simulator (log)")
        ax.axhline(log.q_desired[k, j], color="gray", lw=0.8, ls=":")
        for label, result in runs.items():
            color, ls = styles[label]
            t = np.concatenate([[0.0], result.time])
            ax.plot(t, np.concatenate([[log.q[k, j]], result.q[:, j]]), color=color, ls=ls, lw=1.3, label=label)
            rms = np.sqrt(np.mean((result.q[:, j] - result.log_q[:, j]) ** 2)) * 1e3
            err.plot(result.time, (result.q[:, j] - result.log_q[:, j]) * 1e3, color=color, ls=ls, lw=1.3,
                     label=f"{label}: RMS {rms:.2f} mrad")  # fmt: skip
        for a in (ax, err):
            a.axvspan(0.0, RISE_DURATION, color="tab:green", alpha=0.06, lw=0)
            a.grid(alpha=0.3)
        ax.set_ylabel(f"q{j + 1} [rad]")
        err.set_ylabel(f"q{j + 1} - log [mrad]")
        err.legend(fontsize=7, loc="best")
    axes[0, 0].legend(fontsize=8, loc="lower right")
    axes[0, 0].set_title("step of the set point to 0.1745 rad: the log's PD + gravity law", fontsize=9)
    axes[0, 1].set_title("error against the log (shaded: the fit window)", fontsize=9)
    axes[2, 0].set_xlabel("time after the step [s]")
    axes[2, 1].set_xlabel("time after the step [s]")
    out = Path(path)
    return atomic_write(out, lambda tmp: fig.savefig(tmp, format="png"))
