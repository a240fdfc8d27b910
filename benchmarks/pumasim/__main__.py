"""``python -m benchmarks.pumasim COMMAND``: the course simulator's log against this project's plants.

Commands (each prints what it measures; README.md next to this file quotes the output):

* ``geometry``: the log's tip from its q, with the PUMA geometry, the seed chain, a free fit.
* ``torques``: how well PD + bias (with each plant's G, with and without C dq) explains the logged torque.
* ``mass-matrix``: the plants' M and G against the full 6-link chain with joints 1, 4, 6 frozen.
* ``fit``: the equation-error fit of the simulator's joints on the rise (and ``--replay-fit``, the
  output-error fit for comparison); the replay of each fit, rise and held-back settling.
* ``replay``: the step replay's RMS q error per joint for the default plant, the pumasim plant and
  the candidate causes one at a time (motor inertia placement, friction, torque delay, integrator).
* ``figure PATH``: q(t) of the log, the default plant and the pumasim plant (PNG).
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np

from benchmarks.pumasim import checks
from benchmarks.pumasim.fit import fit_joints, free_mass_fit, holding_torques, pumasim_plant, replay_fit
from benchmarks.pumasim.log import load_log
from benchmarks.pumasim.replay import Law, Replay, replay
from puma_env.files import file_path_problem
from puma_env.model import MODEL_XML, Plant, load_model
from puma_env.provenance import COULOMB, MOTOR_INERTIA, VISCOUS
from puma_env.puma560 import PUMASIM_JOINTS, MotorInertia, pumasim_spec
from train.help_format import command_parser
from train.identify import coefficient_text


def _mrad(values: np.ndarray) -> str:
    return " / ".join(f"{v * 1e3:5.2f}" for v in values)


def _replay_row(name: str, result: Replay) -> str:
    w = result.windows()
    cells = [_mrad(result.rms(w[key])) for key in ("rise (fit)", "settling (held back)", "all")]
    worst = _mrad(np.max(np.abs(result.q - result.log_q), axis=0))
    return f"| {name} | " + " | ".join(cells) + f" | {worst} |"


def _replay_header() -> str:
    return (
        "| plant / law | RMS rise 0-0.25 s [mrad] | RMS settling 0.25-0.8 s (held back) | RMS all | max |\n"
        "|---|---|---|---|---|"
    )


def cmd_geometry(_: argparse.Namespace) -> None:
    for name, value in checks.geometry_residuals().items():
        print(f"{name:28s} {value:.3g}" + (" m" if not name.startswith("  fitted") else ""))


def cmd_torques(_: argparse.Namespace) -> None:
    print("| bias model | law | gains | RMS residual per joint [Nm] | kp / kv per joint |\n|---|---|---|---|---|")
    for plant in (Plant.DEFAULT, Plant.PUMASIM):
        model = load_model(plant=plant)
        for coriolis in (False, True):
            for free in (False, True):
                rms, gains = checks.torque_residuals(model, coriolis, free)
                law = "PD + C dq + G" if coriolis else "PD + G"
                fit = "fitted" if free else "400 / 40"
                g = ", ".join(f"{kp:.1f}/{kv:.2f}" for kp, kv in gains)
                print(f"| {plant.value} | {law} | {fit} | {' / '.join(f'{v:.4f}' for v in rms)} | {g} |")
    print("\nprm details the log's gravity sees (PD + G, 400 / 40, G of the pumasim links with one change):")
    for name, links in checks.link_variants().items():
        model = pumasim_spec(str(MODEL_XML), links=links).compile()
        rms, _ = checks.torque_residuals(model, coriolis=False, free_gains=False)
        print(f"  {name}: RMS residual {' / '.join(f'{v:.4f}' for v in rms)} Nm")


def cmd_mass_matrix(_: argparse.Namespace) -> None:
    print("worst difference over 200 configurations in the joint ranges and the log's two rest poses:")
    for name, (dm, dg) in checks.mass_matrix_comparison().items():
        print(f"  {name}: |dM| {dm:.3g} kg m^2" + ("" if np.isnan(dg) else f", |dG| {dg:.3g} Nm"))
    np.set_printoptions(precision=4, suppress=True)
    q = load_log().q[0]
    print(f"at the log's start q = {q}:")
    for name, m in checks.mass_matrices_at(q).items():
        print(f"  {name}:\n{m}")


def cmd_fit(args: argparse.Namespace) -> None:
    extra = (0, 1, 2) if args.extra_all else (0,)
    joints, stats = fit_joints(extra_joints=extra)
    print(f"equation-error fit on the rise (extra inertia on joints {[j + 1 for j in extra]}):")
    for j in range(3):
        se, bound = stats["stderr"][j], stats["at_bound"][j]
        coefficients = (joints.viscous[j], joints.coulomb[j], joints.extra_inertia[j])[: len(se)]
        shown = [coefficient_text(*values) for values in zip(coefficients, se, bound, strict=True)]
        line = f"  joint {j + 1}: viscous {shown[0]} Nm s/rad, Coulomb {shown[1]} Nm"
        if j in extra:
            line += f", extra inertia {shown[2]} kg m^2"
        print(line + f"; residual RMS {stats['rms'][j]:.3f} Nm")
    free = free_mass_fit()
    print("model-free: a constant M row, viscous, Coulomb per joint fitted to the first 0.6 s:")
    for j in range(3):
        print(f"  joint {j + 1}: M row {np.round(free[j, :3], 3)}, viscous {free[j, 3]:.2f}, Coulomb {free[j, 4]:.2f}")
    hold = holding_torques(joints=joints)
    print("largest friction torque holding a joint still after the step [Nm]: " + " / ".join(f"{v:.3f}" for v in hold))
    law = Law(load_model(plant=Plant.PUMASIM))
    print(_replay_header())
    print(_replay_row("the fit above", replay(pumasim_plant(joints), law)))
    print(_replay_row("PUMASIM_JOINTS (the plant)", replay(load_model(plant=Plant.PUMASIM), law)))
    if args.replay_fit:
        output = replay_fit(joints)
        print(
            "output-error fit on the rise: viscous "
            + ", ".join(f"{v:.3f}" for v in output.viscous)
            + "; Coulomb "
            + ", ".join(f"{v:.3f}" for v in output.coulomb)
            + f"; extra inertia {output.extra_inertia[0]:.3f}"
        )
        print(_replay_row("output-error fit", replay(pumasim_plant(output), law)))


def _variants() -> list[tuple[str, mujoco.MjModel, Law, dict]]:
    default = load_model()
    pumasim = load_model(plant=Plant.PUMASIM)
    law_pumasim = Law(pumasim)
    prm = replace(
        PUMASIM_JOINTS, placement=MotorInertia.ARMATURE, viscous=VISCOUS, coulomb=COULOMB, extra_inertia=(0.0,) * 3
    )
    prm_link = replace(prm, placement=MotorInertia.LINK)
    fitted_armature = replace(PUMASIM_JOINTS, placement=MotorInertia.ARMATURE)
    no_extra = replace(PUMASIM_JOINTS, extra_inertia=(0.0,) * 3)
    out = [
        ("default, PD + C dq + G (default's)", default, Law(default, coriolis=True), {}),
        ("default, PD + G (default's)", default, Law(default), {}),
        ("default, PD + G (the log's)", default, law_pumasim, {}),
        ("PUMA geometry and links; prm armature and friction", pumasim_plant(prm), law_pumasim, {}),
        ("+ motor inertia on the links (prm friction)", pumasim_plant(prm_link), law_pumasim, {}),
        ("fitted friction, motor inertia as armature", pumasim_plant(fitted_armature), law_pumasim, {}),
        ("fitted friction, no extra inertia on joint 1", pumasim_plant(no_extra), law_pumasim, {}),
        ("**pumasim plant** (motor on links, fitted friction)", pumasim, law_pumasim, {}),
        ("pumasim, torque one period late", pumasim, law_pumasim, {"delay": 1}),
        ("pumasim, 1 physics step per period", pumasim, law_pumasim, {"substeps": 1}),
        ("pumasim, 10 physics steps per period", pumasim, law_pumasim, {"substeps": 10}),
    ]
    for name, integrator in (("Euler", mujoco.mjtIntegrator.mjINT_EULER), ("RK4", mujoco.mjtIntegrator.mjINT_RK4)):
        model = load_model(plant=Plant.PUMASIM)
        model.opt.integrator = integrator
        out.append((f"pumasim, {name} integrator", model, law_pumasim, {}))
    return out


def cmd_replay(_: argparse.Namespace) -> None:
    print(f"prm joints: motor inertia {MOTOR_INERTIA}, viscous {VISCOUS}, Coulomb {COULOMB}")
    print(_replay_header())
    for name, plant, law, options in _variants():
        print(_replay_row(name, replay(plant, law, **options)))


def cmd_figure(args: argparse.Namespace) -> None:
    from benchmarks.pumasim.figure import draw_replay

    print(draw_replay(args.path))


def command_help() -> dict[str, str]:
    """What each command does: the bullets of this module's docstring, by command name."""
    bullets = " ".join(__doc__.split("\n\n")[2].split()).split("* ")[1:]
    return {b.split("``")[1].split()[0]: b.split(": ", 1)[1].strip() for b in bullets}


def main(argv: list[str] | None = None) -> None:
    parser = command_parser("python -m benchmarks.pumasim", __doc__)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", help="what to measure")
    helps = command_help()

    def command(name: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=helps[name], description=helps[name])

    command("geometry").set_defaults(run=cmd_geometry)
    command("torques").set_defaults(run=cmd_torques)
    command("mass-matrix").set_defaults(run=cmd_mass_matrix)
    fit = command("fit")
    fit.add_argument("--extra-all", action="store_true", help="an extra inertia on every joint, not on joint 1 only")
    fit.add_argument("--replay-fit", action="store_true", help="also the output-error fit (a few seconds)")
    fit.set_defaults(run=cmd_fit)
    command("replay").set_defaults(run=cmd_replay)
    figure = command("figure")
    figure.add_argument("path", help="PNG to write, e.g. docs/pumasim_replay.png")
    figure.set_defaults(run=cmd_figure)
    args = parser.parse_args(argv)
    problem = file_path_problem("PATH", Path(args.path)) if args.command == "figure" else None
    if problem is None and args.command == "figure" and Path(args.path).suffix.lower() != ".png":
        problem = f"PATH {args.path}: the figure is a PNG, so its name must end in .png"
    if problem:
        figure.error(problem)  # before drawing, not after
    args.run(args)


if __name__ == "__main__":
    main()
