"""The MuJoCo plant: load the planar PUMA and edit it (link lengths, friction, payload).

``assets/puma_planar.xml`` is the single source of truth of the plant. Everything else (torque
limits, link lengths, nominal friction) is read back from a compiled model, never typed again.
"""

from __future__ import annotations

from enum import Enum
from functools import cache
from pathlib import Path
from typing import Literal, NamedTuple

import mujoco
import numpy as np

from puma_env.puma560 import pumasim_spec
from puma_env.validation import check_number

MODEL_XML = Path(__file__).parent / "assets" / "puma_planar.xml"
JOINT_NAMES = ("q1", "q2", "q3")
TIP_SITE = "tip"
PAYLOAD_BODY = "payload"
TARGET_BODY = "target"


class Plant(str, Enum):
    """Which plant ``load_model`` compiles.

    * ``default``: ``assets/puma_planar.xml``, the seed's planar chain (L1 = 0.4115 m) with the
      ``puma560.prm`` links lumped into three bodies (``puma_env.provenance``).
    * ``pumasim``: the course simulator, as its sample log shows it: the PUMA 560's own planar
      geometry and unlumped links (``puma_env.puma560``), the motor inertias on the links they
      drive, and the friction fitted to the log (``puma_env.puma560.PUMASIM_JOINTS``).
    """

    DEFAULT = "default"
    PUMASIM = "pumasim"


PlantName = Plant | Literal["default", "pumasim"]


def as_plant(plant: PlantName) -> Plant:
    """``plant`` as a ``Plant``; a clear error for anything else."""
    try:
        return Plant(plant)
    except ValueError:
        raise ValueError(f"plant must be one of {[p.value for p in Plant]}, got {plant!r}") from None


class LinkLengths(NamedTuple):
    """Planar link lengths [m]: shoulder-elbow, elbow-wrist, wrist-tool tip."""

    l1: float
    l2: float
    l3: float


def _check_nonnegative(name: str, value: float) -> float:
    return check_number(name, value, 0.0)


def load_model(
    link_lengths: LinkLengths | tuple[float, float, float] | None = None,
    friction_scale: float = 1.0,
    payload: float = 0.0,
    path_points: np.ndarray | None = None,
    plant: PlantName = Plant.DEFAULT,
) -> mujoco.MjModel:
    """Compile the planar PUMA.

    Args:
        link_lengths: (L1, L2, L3) [m]; None keeps the XML's (0.4115, 0.4331, 0.16). Only the
            geometry moves; masses and inertias stay those of the XML. The ``pumasim`` plant has
            the PUMA's own geometry and takes None only.
        friction_scale: factor on the XML's viscous damping and Coulomb frictionloss; 0 turns
            friction off, 1.5 is 50 % above nominal.
        payload: extra point mass at the tool tip [kg] (not in the controllers' nominal model).
        path_points: optional (n, 2) task-frame points (x, y) [m] drawn as small visual-only
            spheres (the desired path in renderings); they have no mass and no contacts.
        plant: ``"default"`` or ``"pumasim"`` (see ``Plant``).
    """
    plant = as_plant(plant)
    friction_scale = _check_nonnegative("friction_scale", friction_scale)
    payload = _check_nonnegative("payload", payload)
    if plant is Plant.PUMASIM:
        if link_lengths is not None:
            raise ValueError(
                f"the pumasim plant has the PUMA 560's own geometry; link_lengths must be None, got {link_lengths!r}"
            )
        spec = pumasim_spec(str(MODEL_XML))
    else:
        spec = mujoco.MjSpec.from_file(str(MODEL_XML))
    if link_lengths is not None:
        try:
            lengths = np.asarray(link_lengths, dtype=float)
        except (TypeError, ValueError):  # a string in it, or a ragged nesting: NumPy's words name neither
            lengths = np.full(0, np.nan)
        if lengths.shape != (3,) or not np.all(np.isfinite(lengths)) or np.any(lengths <= 0):
            named = isinstance(link_lengths, str) and link_lengths in [p.value for p in Plant]
            hint = f"; a plant by name is load_model(plant={link_lengths!r}) (PumaTrack-v0's plant={link_lengths!r})"
            raise ValueError(
                f"link_lengths must be three finite lengths > 0 [m], got {link_lengths!r}{hint if named else ''}"
            )
        l1, l2, l3 = lengths
        spec.body("forearm").pos = [l1, 0.0, 0.0]
        spec.body("wrist").pos = [0.0, 0.0, l2]
        spec.site(TIP_SITE).pos = [0.0, 0.0, l3]
        spec.body(PAYLOAD_BODY).pos = [0.0, 0.0, l3]
        spec.geom("upper_arm").fromto = [0.0, 0.0, 0.0, l1, 0.0, 0.0]
        spec.geom("forearm").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, l2]
        spec.geom("tool").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, l3]
    for name in JOINT_NAMES:
        joint = spec.joint(name)
        joint.damping = [d * friction_scale for d in np.atleast_1d(joint.damping)]
        joint.frictionloss = joint.frictionloss * friction_scale
    if payload > 0.0:
        body = spec.body(PAYLOAD_BODY)
        body.mass = payload
        # A small sphere's inertia keeps the compiler happy; a point mass in all but name.
        body.inertia = [2.0 / 5.0 * payload * 0.02**2] * 3
    if path_points is not None:
        points = np.asarray(path_points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2 or not np.all(np.isfinite(points)):
            raise ValueError(f"path_points must be a finite (n, 2) array, got shape {points.shape}")
        world = spec.worldbody
        for x, y in points:
            world.add_geom(
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[0.004, 0.0, 0.0],
                pos=[x, -0.01, y],
                rgba=[0.1, 0.6, 0.2, 0.6],
                contype=0,
                conaffinity=0,
                group=1,
            )
    return spec.compile()


@cache
def _nominal_model() -> mujoco.MjModel:
    return load_model()


def joint_offsets(model: mujoco.MjModel | None = None) -> np.ndarray:
    """(0, delta, -delta) [rad]: the tip of a compiled model is ``kinematics.forward(q + offsets,
    link_lengths(model))``. delta = atan2(a3, d4) turns the forearm to the wrist centre when the wrist
    sits off the forearm's axis (the PUMA's a3 offset); 0 for the default plant."""
    model = _nominal_model() if model is None else model
    wrist = model.body("wrist").pos
    delta = float(np.arctan2(wrist[0], wrist[2]))
    return np.array([0.0, delta, -delta])


def torque_limits(model: mujoco.MjModel | None = None) -> np.ndarray:
    """The actuators' torque limits [Nm], read from ``actuator_ctrlrange`` (a fresh copy)."""
    model = _nominal_model() if model is None else model
    return model.actuator_ctrlrange[:, 1].copy()


def link_lengths(model: mujoco.MjModel | None = None) -> LinkLengths:
    """(L1, L2, L3) [m] of a compiled model, from its body and site positions."""
    model = _nominal_model() if model is None else model
    l1 = float(np.linalg.norm(model.body("forearm").pos))
    l2 = float(np.linalg.norm(model.body("wrist").pos))
    l3 = float(np.linalg.norm(model.site(TIP_SITE).pos))
    return LinkLengths(l1, l2, l3)


@cache
def default_link_lengths() -> LinkLengths:
    """The XML's (L1, L2, L3) [m]; cached, as every kinematics call without lengths reads it."""
    return link_lengths(_nominal_model())


def joint_ranges(model: mujoco.MjModel | None = None) -> np.ndarray:
    """(3, 2) joint ranges [rad] (a fresh copy)."""
    model = _nominal_model() if model is None else model
    return model.jnt_range.copy()


def nominal_friction(model: mujoco.MjModel | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(viscous [Nm s/rad], Coulomb [Nm]) per joint of a compiled model (fresh copies)."""
    model = _nominal_model() if model is None else model
    return model.dof_damping.copy(), model.dof_frictionloss.copy()


def set_payload(model: mujoco.MjModel, mass: float) -> None:
    """Change the tool-tip point mass of a compiled model in place [kg] (domain randomization)."""
    mass = _check_nonnegative("payload", mass)
    body = model.body(PAYLOAD_BODY)
    body.mass[:] = mass
    body.inertia[:] = 2.0 / 5.0 * mass * 0.02**2


def link_inertia(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(body masses [kg], body inertias [kg m^2], joint armatures [kg m^2]) of a compiled model,
    fresh copies: what ``set_inertia_scale`` scales (all but the payload body's)."""
    return model.body_mass.copy(), model.body_inertia.copy(), model.dof_armature.copy()


def set_inertia_scale(model: mujoco.MjModel, nominal: tuple[np.ndarray, np.ndarray, np.ndarray], scale: float) -> None:
    """Every link's mass and inertia and every motor's reflected inertia (armature) of a compiled
    model set to ``scale`` times ``nominal`` (from ``link_inertia``), in place; the payload is kept."""
    scale = check_number("inertia scale", scale, 0.0, strict=True)
    mass, inertia, armature = nominal
    links = np.ones(model.nbody, dtype=bool)
    links[model.body(PAYLOAD_BODY).id] = False
    model.body_mass[links] = scale * mass[links]
    model.body_inertia[links] = scale * inertia[links]
    model.dof_armature[:] = scale * armature


def set_friction(model: mujoco.MjModel, viscous: np.ndarray, coulomb: np.ndarray) -> None:
    """Set per-joint viscous damping and Coulomb frictionloss of a compiled model in place."""
    model.dof_damping[:] = viscous
    model.dof_frictionloss[:] = coulomb
