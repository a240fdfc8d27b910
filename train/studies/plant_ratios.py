"""How far the course simulator's dynamics lie from the default plant's: the measurement behind
the randomization ranges of ``configs/ppo_torque_tracker.yaml``.

    python -m train.studies.plant_ratios [--samples 2000]

Prints, per joint, the range of pumasim's mass-matrix diagonal M_ii(q) over the default plant's
(uniform q in the joint ranges, seeded), and the ratio of each friction term (viscous, Coulomb).
Both plants are ``puma_env.model.load_model``'s; pumasim holds the course simulator's values from
``puma560.prm``.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from puma_env.model import joint_ranges, load_model, nominal_friction
from train.help_format import command_parser


def mass_diagonal(model: mujoco.MjModel, q: np.ndarray) -> np.ndarray:
    """(n, 3) diagonal of M(q) [kg m^2] of ``model`` at each row of q (motor inertia included)."""
    data = mujoco.MjData(model)
    full = np.zeros((model.nv, model.nv))
    out = np.empty((len(q), model.nv))
    for row, qi in enumerate(q):
        data.qpos[:] = qi
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        out[row] = np.diag(full)
    return out


def plant_ratios(samples: int = 2000, seed: int = 0) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per quantity, (lowest, highest) per joint of pumasim's value over the default plant's."""
    default, pumasim = load_model(plant="default"), load_model(plant="pumasim")
    ranges = joint_ranges(default)
    q = np.random.default_rng(seed).uniform(ranges[:, 0], ranges[:, 1], (samples, 3))
    mass = mass_diagonal(pumasim, q) / mass_diagonal(default, q)
    (viscous_d, coulomb_d), (viscous_p, coulomb_p) = nominal_friction(default), nominal_friction(pumasim)
    return {
        "M_ii(q)": (mass.min(axis=0), mass.max(axis=0)),
        "viscous friction": (viscous_p / viscous_d, viscous_p / viscous_d),
        "Coulomb friction": (coulomb_p / coulomb_d, coulomb_p / coulomb_d),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.studies.plant_ratios", __doc__)
    parser.add_argument("--samples", type=int, default=2000, help="joint configurations drawn (default 2000)")
    args = parser.parse_args(argv)
    if args.samples < 1:
        parser.error(f"--samples must be >= 1, got {args.samples}")
    print(f"{'pumasim / default':<20} {'joint 1':>13} {'joint 2':>13} {'joint 3':>13}")
    for name, (low, high) in plant_ratios(args.samples).items():
        cells = [f"{lo:.2f}" if np.isclose(lo, hi) else f"{lo:.2f}-{hi:.2f}" for lo, hi in zip(low, high, strict=True)]
        print(f"{name:<20} {cells[0]:>13} {cells[1]:>13} {cells[2]:>13}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
