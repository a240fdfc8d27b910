"""``puma-identify LOG --out model.yaml``: a robot model from a log in the course simulator's format.

It fits what the log determines (``puma_env.identification.fit``): the PUMA's planar geometry from
the tip columns, the joint law of the log, the motor inertia's placement, each joint's viscous and
Coulomb friction and the extra inertia the move needs; it keeps from the nominal model (``puma560.prm``)
what the log cannot tell and says so. It prints the fits' residuals and the replay of the log's law
on the identified plant, on the fitted rows and on the held-back rest, and writes a model file that
``controllers.make_controller(name, model=PATH)``, ``gym.make("PumaTrack-v0", robot_model=PATH)``
and ``puma-eval --controllers osc_observer@PATH`` load. A log it cannot use gets one line naming the
problem (exit code 2).
"""

from __future__ import annotations

if __name__ == "__main__":  # python -m train.identify: through the launcher, which loads this module's imports
    from train.launch import puma_identify  # inside its Ctrl-C handler (as train.identify)

    raise SystemExit(puma_identify())

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yaml

from puma_env.files import atomic_write_text, file_path_problem
from puma_env.identification.fit import (
    GRAVITY_RESIDUAL,
    MIN_MOVING_ROWS,
    MIN_TRAVEL,
    SIGNIFICANT,
    Identified,
    identify,
    moves_enough,
    window_motion,
)
from puma_env.identification.log import LogError, StepLog, read_step_log
from puma_env.identification.replay import REPLAY_DURATION, RISE_DURATION, window_rows
from puma_env.puma560 import MotorInertia
from puma_env.robot_model import model_file_mapping, model_from_mapping
from train.help_format import HelpFormatter

KEPT = "the links' masses, centres of mass and inertias, and the motor inertias (puma560.prm)"


def _triple(values: Sequence[float], digits: int = 2) -> str:
    return " / ".join(f"{v:.{digits}f}" for v in values)


def coefficient_text(value: float, se: float, at_bound: bool) -> str:
    """A fitted coefficient as printed: value ± standard error, or "0 (at bound)" (it has none)."""
    return "0 (at bound)" if at_bound else f"{value:.3f} ± {se:.3f}"


def report(result: Identified, fit_s: float, replay_s: float) -> list[str]:
    """The lines ``puma-identify`` prints."""
    g, j, law = result.geometry, result.joints, result.law
    lengths = ", ".join(
        f"{name} = {value:.5f} ± {se:.1g}"
        for name, value, se in zip(g.geometry._fields, g.geometry, g.stderr, strict=True)
    )
    lines = [
        "geometry (tip columns, every row) [m]:",
        f"  {lengths}",
        f"  residual RMS {g.rms:.2g} m, worst {g.worst:.2g} m",
        "the log's law, tau = kp (q_d - q) - kv dq + G(q):",
        f"  kp {_triple(law.kp)} Nm/rad, kv {_triple(law.kv)} Nm s/rad",
        f"  residual RMS {_triple(law.rms, 4)} Nm",
    ]
    if result.gravity_differs:
        lines.append(
            f"  warning: above {GRAVITY_RESIDUAL:g} Nm, the log's gravity is not the prm links': "
            "Coulomb is not determined"
        )
    other = {p: rms for p, rms in result.placement_rms.items() if p is not j.placement}
    lines.append(
        f"motor inertia: {'on the links' if j.placement is MotorInertia.LINK else 'as joint armature'} "
        f"(fit residual {result.placement_rms[j.placement]:.3f} Nm; "
        + "; ".join(f"{p.value}: {rms:.3f} Nm" for p, rms in other.items())
        + ")"
    )
    lines.append(f"joints (equation error on the first {fit_s:g} s after the step):")
    for k in range(3):
        se, bound = result.joint_stats["stderr"][k], result.joint_stats["at_bound"][k]
        friction = zip((j.viscous[k], j.coulomb[k]), se[:2], bound[:2], strict=True)
        viscous, coulomb = (coefficient_text(*values) for values in friction)
        lines.append(f"  joint {k + 1}: viscous {viscous} Nm s/rad, Coulomb {coulomb} Nm")
        extra = f"extra inertia {j.extra_inertia[k]:.3f} ± {se[2]:.3f} kg m^2; " if k in result.extra_joints else ""
        lines.append(f"           {extra}residual RMS {result.joint_stats['rms'][k]:.3f} Nm")
    if any(b for k in range(3) for b in result.joint_stats["at_bound"][k][:2]):
        lines.append("  (at bound: the fit wants less than 0, the model has 0)")
    windows = result.replay.windows()
    fit, held = (result.replay.rms(windows[key]) * 1e3 for key in ("rise (fit)", "settling (held back)"))
    period, end = float(result.replay.time[0]), float(result.replay.time[-1])
    shown = f"{replay_s:g}" if end > replay_s - period else f"{end:.3g}"  # a log that ends sooner: its end
    lines += [
        "replay of the log's law on the identified plant, RMS q error per joint [mrad]:",
        f"  fitted 0-{fit_s:g} s {_triple(fit)}",
        f"  held back {fit_s:g}-{shown} s {_triple(held)}",
        "kept from the nominal model (the log does not determine them):",
        f"  {KEPT}",
    ]
    undetermined = [f"joint {k + 1}" for k in range(3) if k not in result.extra_joints]
    if undetermined:
        lines.append(
            f"  and no extra inertia on {', '.join(undetermined)} (its fit is below {SIGNIFICANT:g} standard errors)"
        )
    return lines


def model_file(result: Identified, log: Path, lines: Sequence[str]) -> dict:
    """The model file's contents: the model, and what it was fitted from as notes."""
    return {
        **model_file_mapping(result.geometry.geometry, result.joints),
        "identified_from": str(log),
        "kept_from_nominal": KEPT,
        "report": list(lines),
    }


def build_parser() -> argparse.ArgumentParser:
    summary = __doc__.splitlines()[0].partition("``: ")[2]  # the first line, after the usage it shows
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter, prog="puma-identify", description=summary[:1].upper() + summary[1:]
    )
    parser.add_argument("log", type=Path, help="a log in the course simulator's TSV format (benchmarks/pumasim/)")
    parser.add_argument("--out", required=True, metavar="MODEL.yaml", help="the model file to write")
    parser.add_argument(
        "--fit-seconds",
        type=float,
        default=RISE_DURATION,
        metavar="S",
        help="the fit window after the step [s] (default %(default)g)",
    )
    parser.add_argument(
        "--replay-seconds",
        type=float,
        default=REPLAY_DURATION,
        metavar="S",
        help="the replay after the step [s] (default %(default)g)",
    )
    return parser


def fit_window_problem(log: StepLog, fit_seconds: float) -> str | None:
    """Why the ``--fit-seconds`` window is too short for every joint to move enough to fit (the
    fit's own test, ``moves_enough``) where a longer window of the log is not, naming the shortest
    that is; None otherwise (a log that moves too little in any window is the fit's own error)."""
    k, period = log.step_index, log.control_period
    if k == 0 or k >= len(log.time) - 1:
        return None
    moving, travel = window_motion(log)  # row i: the window of i + 1 rows
    enough = moves_enough(moving, travel)
    n = min(window_rows(fit_seconds, period), len(enough))
    if not enough.all(axis=1).any() or (n > 0 and enough[n - 1].all()):
        return None
    held = f"{n} rows after the step (one every {period * 1e3:.4f} ms)"
    if n > 0:
        j = int(np.argmin(enough[n - 1]))
        held += (
            f", in which joint {j + 1} moves {float(travel[n - 1, j]):.2g} rad in {int(moving[n - 1, j])} moving rows"
        )
    shortest = (int(np.argmax(enough.all(axis=1))) + 1) * period
    scale = 10.0 ** (math.floor(math.log10(shortest)) - 2)  # 3 digits, rounded up: a window that holds them
    return (
        f"--fit-seconds {fit_seconds:g} is too short: the fit window holds {held}; the fit needs {MIN_TRAVEL:g} rad "
        f"and {MIN_MOVING_ROWS} moving rows per joint, which the shortest window holds: "
        f"--fit-seconds {math.ceil(shortest / scale) * scale:.3g}"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI: 0 when the model file is written, 2 for a log or command line it cannot use,
    130 when interrupted (one line on stderr each, and no model file written)."""
    args = build_parser().parse_args(argv)
    try:
        code = _fit_and_write(args)
    except KeyboardInterrupt:  # the model file is written atomically: the one from before, if any, is kept
        print("puma-identify: interrupted; nothing was written", file=sys.stderr)
        return 130
    if code == 0:
        print(f"wrote {args.out}")
    return code


def _fit_and_write(args: argparse.Namespace) -> int:
    try:
        if not (math.isfinite(args.replay_seconds) and 0 < args.fit_seconds < args.replay_seconds):
            raise LogError(
                f"need finite 0 < --fit-seconds < --replay-seconds, got {args.fit_seconds}, {args.replay_seconds}"
            )
        if (problem := file_path_problem("--out", args.out)) is not None:  # before the work, not after it
            raise LogError(problem)
        args.out = Path(args.out)
        if args.out.exists() and args.log.exists() and args.out.samefile(args.log):
            raise LogError(f"--out {args.out} is the log itself: writing the model would overwrite it")
        log = read_step_log(args.log)
        if (problem := fit_window_problem(log, args.fit_seconds)) is not None:
            raise LogError(problem)
        result = identify(log, args.fit_seconds, args.replay_seconds)
    except LogError as error:
        print(f"puma-identify: error: {error}", file=sys.stderr)
        return 2
    lines = [
        f"log: {args.log}",
        f"  {len(log.time)} rows every {log.control_period * 1e3:.4f} ms, "
        f"the step at t = {log.time[log.step_index]:.4f} s",
        *report(result, args.fit_seconds, args.replay_seconds),
    ]
    print("\n".join(lines))
    mapping = model_file(result, args.log, lines)
    try:  # what every loader checks (robot_model=, model=, NAME@PATH): a file none takes is not written
        model_from_mapping(mapping, "the fitted model")
    except ValueError as error:
        print(f"puma-identify: error: {error}: no loader takes it, so nothing was written", file=sys.stderr)
        return 2
    try:
        # Through a temporary file: a failed write leaves no half-written model file under --out.
        text = yaml.safe_dump(mapping, sort_keys=False, allow_unicode=True)
        atomic_write_text(args.out, text)
    except OSError as error:
        print(f"puma-identify: error: --out {args.out}: cannot write it ({error.strerror or error})", file=sys.stderr)
        return 2
    return 0
