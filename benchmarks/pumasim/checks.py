"""The log's geometry and torques, and the mass matrices of the plants against the full PUMA chain."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from benchmarks.pumasim.log import StepLog, load_log
from benchmarks.pumasim.replay import KP, KV, REPLAY_DURATION, bias_torque
from puma_env import kinematics
from puma_env.identification.fit import geometry_basis
from puma_env.model import MODEL_XML, default_link_lengths, load_model, torque_limits
from puma_env.puma560 import LINKS, PUMASIM_JOINTS, LinkRow, full_chain_spec, planar_mass_and_gravity, pumasim_spec


def geometry_residuals(log: StepLog | None = None) -> dict[str, float]:
    """Worst |x, y| error [m] of the log's tip from its q: PUMA geometry, seed chain, and the best
    PUMA geometry by linear least squares on every row (x, y are linear in a2, a3, d4, l3)."""
    log = load_log() if log is None else log
    basis = geometry_basis(log.q)
    target = np.concatenate([log.pose[:, 0], log.pose[:, 1]])
    best, *_ = np.linalg.lstsq(basis, target, rcond=None)
    return {
        "puma560.prm geometry": float(np.max(np.abs(kinematics.forward_puma(log.q)[:, :2] - log.pose[:, :2]))),
        "seed chain": float(np.max(np.abs(kinematics.forward(log.q, default_link_lengths())[:, :2] - log.pose[:, :2]))),
        "least-squares geometry": float(np.max(np.abs(basis @ best - target))),
        "seed chain vs PUMA, along C4": seed_chain_gap_on_c4("puma"),  # at the q putting the tip on it
        "  at the seed chain's q for C4": seed_chain_gap_on_c4("seed"),
        **{f"  fitted {name}": float(v) for name, v in zip(("a2", "a3", "d4", "l3"), best, strict=True)},
    }


def seed_chain_gap_on_c4(solved_by: str) -> float:
    """Worst tip distance [m] between the seed chain and the PUMA geometry at the same q, along the
    lab's C4 path (three blended circles) solved on the elbow-down branch of the PUMA geometry
    (``"puma"``: where the plant's tip is on the path) or of the seed chain (``"seed"``: the joint
    angles a controller on the seed's model steers to)."""
    from puma_env.trajectories import preset

    trajectory = preset("blended_circles")
    poses = trajectory.sample(np.linspace(0.0, trajectory.duration, 2001))[0]
    q = kinematics.inverse_puma(poses) if solved_by == "puma" else kinematics.inverse(poses)
    gap = kinematics.forward(q, default_link_lengths())[:, :2] - kinematics.forward_puma(q)[:, :2]
    return float(np.max(np.hypot(gap[:, 0], gap[:, 1])))


def move_rows(log: StepLog, duration: float = REPLAY_DURATION) -> np.ndarray:
    k = log.step_index
    return np.arange(k, k + round(duration / log.control_period))


def torque_residuals(
    bias_model: mujoco.MjModel, coriolis: bool, free_gains: bool, log: StepLog | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """RMS [Nm] per joint of the logged torque minus the PD + bias law, over the unsaturated rows of
    the 0.8 s after the step; with ``free_gains``, kp and kv per joint by least squares (returned)."""
    log = load_log() if log is None else log
    rows = move_rows(log)
    data = mujoco.MjData(bias_model)
    bias = np.array([bias_torque(bias_model, data, log.q[i], log.dq[i] if coriolis else None) for i in rows])
    limits = torque_limits()
    rms, gains = np.zeros(3), np.zeros((3, 2))
    for j in range(3):
        ok = np.abs(log.torque[rows, j]) < limits[j] - 1e-3
        y = (log.torque[rows, j] - bias[:, j])[ok]
        a = np.column_stack([(log.q_desired - log.q)[rows, j], -log.dq[rows, j]])[ok]
        gains[j] = np.linalg.lstsq(a, y, rcond=None)[0] if free_gains else (KP, KV)
        rms[j] = np.sqrt(np.mean((y - a @ gains[j]) ** 2))
    return rms, gains


def link_variants() -> dict[str, dict[int, LinkRow]]:
    """The prm's links, and each with one detail that the default plant's lumping drops."""

    def changed(joint: int, com: tuple[float, float, float]) -> dict[int, LinkRow]:
        return {**LINKS, joint: replace(LINKS[joint], com=com)}

    return {
        "as in puma560.prm": dict(LINKS),
        "link 4's com at the wrist centre (the default's lumping)": changed(4, (0.0, 0.0, 0.0)),
        "link 2 without its 6 mm offset across the arm (the default's)": changed(2, (0.068, 0.0, -0.016)),
        "link 3 without its 14 mm offset along the joint axis": changed(3, (0.0, -0.143, 0.0)),
    }


def mass_matrix(model: mujoco.MjModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M, G) of a planar plant at q (M with its armature and rotors)."""
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    full = np.zeros((3, 3))
    mujoco.mj_fullM(model, data, full)
    return full, data.qfrc_bias.copy()


def rigid_plants() -> dict[str, mujoco.MjModel]:
    """The two plants without motor inertia (rigid links only), to hold against the full chain."""
    default = load_model()
    default.dof_armature[:] = 0.0
    no_motor = replace(PUMASIM_JOINTS, motor_inertia=(0.0,) * 3, extra_inertia=(0.0,) * 3)
    return {
        "pumasim plant": pumasim_spec(str(MODEL_XML), no_motor).compile(),
        "default plant (lumped, seed chain)": default,
    }


def sample_configurations(n: int = 200, seed: int = 0) -> np.ndarray:
    """Configurations inside the plant's joint ranges, and the log's start and end."""
    ranges = load_model().jnt_range
    rng = np.random.default_rng(seed)
    log = load_log()
    return np.vstack([rng.uniform(ranges[:, 0], ranges[:, 1], (n, 3)), log.q[[0, -1]]])


def mass_matrix_comparison() -> dict[str, tuple[float, float]]:
    """Worst |M - M_chain| [kg m^2] and |G - G_chain| [Nm] over ``sample_configurations`` against the
    frozen 6-link chain (rigid bodies only), and what the motor-inertia placement changes."""
    chain = full_chain_spec().compile()
    plants = rigid_plants()
    out: dict[str, tuple[float, float]] = {}
    qs = sample_configurations()
    for name, plant in plants.items():
        dm = dg = 0.0
        for q in qs:
            m_ref, g_ref = planar_mass_and_gravity(chain, q)
            m, g = mass_matrix(plant, q)
            dm, dg = max(dm, float(np.max(np.abs(m - m_ref)))), max(dg, float(np.max(np.abs(g - g_ref))))
        out[name] = (dm, dg)
    default = load_model()
    pumasim = load_model(plant="pumasim")
    placement = max(float(np.max(np.abs(mass_matrix(pumasim, q)[0] - mass_matrix(default, q)[0]))) for q in qs)
    out["pumasim vs default, full M (motor inertia on links vs armature)"] = (placement, float("nan"))
    return out


def mass_matrices_at(q: np.ndarray) -> dict[str, np.ndarray]:
    chain = full_chain_spec().compile()
    rigid = rigid_plants()
    return {
        "full 6-link chain (rigid)": planar_mass_and_gravity(chain, q)[0],
        "default plant (rigid)": mass_matrix(rigid["default plant (lumped, seed chain)"], q)[0],
        "default plant (with armature)": mass_matrix(load_model(), q)[0],
        "pumasim plant (with motor inertia)": mass_matrix(load_model(plant="pumasim"), q)[0],
    }
