"""What the robot believes it is: its own model of the arm, by name or from a model file.

A robot model is a compiled ``MjModel`` the robot computes with, never the plant it drives:

* ``"seed"``: the seed's chain (L1 = 0.4115 m) and three lumped links, ``load_model()``; what every
  controller and the env's encoder view used before a model could be chosen.
* ``"pumasim"``: the course simulator as identified from its log (``load_model(plant="pumasim")``):
  the PUMA 560's geometry with its forearm offset, the unlumped ``puma560.prm`` links, the motor
  inertia on the links, the fitted friction.
* a model file (YAML, what ``puma-identify`` writes): the PUMA's planar geometry (a2, a3, d4, l3
  [m]; a2, d4 and l3 in [0.001, 10], a3 in [-10, 10]: ``MAX_LENGTH``) and per joint the motor
  inertia, its placement, viscous and Coulomb friction and an extra inertia (each >= 0); the links'
  masses and inertias are the prm's (``puma_env.puma560.LINKS``).

``robot_model=`` of the env and ``model=`` of ``controllers.make_controller`` take the same values.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from puma_env.model import MODEL_XML, LinkLengths, Plant, joint_offsets, link_lengths, load_model
from puma_env.puma560 import JointModel, MotorInertia, PumaGeometry, pumasim_spec
from puma_env.validation import check_number
from puma_env.yaml_files import read_yaml_file

ROBOT_MODELS: tuple[str, ...] = ("seed", "pumasim")
RobotModelName = str | os.PathLike[str]
MODEL_FILE_KEYS = ("geometry", "joints")  # required; anything else (the fit's record) is kept as notes
_JOINT_KEYS = ("motor_inertia", "placement", "viscous", "coulomb", "extra_inertia")


@dataclass(frozen=True)
class RobotKinematics:
    """The tip as the robot computes it: ``kinematics.forward(q + offsets, lengths)``."""

    lengths: LinkLengths
    offsets: np.ndarray  # (3,) rad

    @property
    def key(self) -> tuple[float, ...]:
        return (*self.lengths, *self.offsets.tolist())


def kinematics_of(model: mujoco.MjModel) -> RobotKinematics:
    """The seed-form chain of a compiled planar model (its link lengths and joint offsets)."""
    return RobotKinematics(link_lengths(model), joint_offsets(model))


# [m] each length of a model file's geometry at most: ten times the PUMA 560's whole reach (1.03 m),
# so a length given in mm (a2: 431.8) is refused, and the chain's sums and squares stay finite (a2:
# 1e300 gave inf link lengths deep inside a run). a2, d4 and l3 at least 1 mm: each is a link's
# geom, which MuJoCo refuses below about 1e-9 m ("fromto points too close", naming neither file nor key).
MAX_LENGTH = 10.0
MIN_LINK_LENGTH = 1e-3


def _triple(where: str, name: str, value: Any) -> tuple[float, float, float]:
    items = value if isinstance(value, (list, tuple)) else None
    if items is None or len(items) != 3 or any(isinstance(v, (bool, str, bytes)) for v in items):
        array = None  # true is no inertia, though NumPy reads it as 1
    else:
        try:
            array = np.asarray(items, dtype=float)
        except (TypeError, ValueError):
            array = None
    if array is None or array.shape != (3,) or not np.isfinite(array).all() or (array < 0).any():
        raise ValueError(f"{where}: joints.{name} must be a list of 3 finite numbers >= 0, got {value!r}")
    return (float(array[0]), float(array[1]), float(array[2]))


def _length(where: str, name: str, value: Any) -> float:
    """A geometry length [m]: a3 (an offset, of either sign) within +-MAX_LENGTH, the others links
    of MIN_LINK_LENGTH to MAX_LENGTH."""
    minimum = -MAX_LENGTH if name == "a3" else MIN_LINK_LENGTH
    return check_number(f"{where}: geometry.{name}", value, minimum, unit="m", maximum=MAX_LENGTH)


def model_from_mapping(data: Any, where: str = "model file") -> tuple[PumaGeometry, JointModel]:
    """The geometry and joints of a model file's contents (a mapping); ValueError naming the bad key."""
    if not isinstance(data, Mapping):
        raise ValueError(f"{where}: a model file is a mapping with keys {', '.join(MODEL_FILE_KEYS)}, got {data!r}")
    missing = [key for key in MODEL_FILE_KEYS if key not in data]
    if missing:
        raise ValueError(f"{where}: missing key(s) {', '.join(missing)}")
    geometry, joints = data["geometry"], data["joints"]
    if not isinstance(geometry, Mapping) or set(geometry) != set(PumaGeometry._fields):
        keys = ", ".join(PumaGeometry._fields)
        raise ValueError(f"{where}: geometry must have exactly the keys {keys}, got {geometry!r}")
    values = PumaGeometry(*(_length(where, name, geometry[name]) for name in PumaGeometry._fields))
    if not isinstance(joints, Mapping) or set(joints) - set(_JOINT_KEYS):
        raise ValueError(f"{where}: joints must be a mapping with keys among {', '.join(_JOINT_KEYS)}, got {joints!r}")
    placements = [p.value for p in MotorInertia]
    placement = joints.get("placement", MotorInertia.LINK.value)
    if placement not in placements:
        raise ValueError(f"{where}: joints.placement must be one of {placements}, got {placement!r}")
    zero = [0.0, 0.0, 0.0]
    triples = {name: _triple(where, name, joints.get(name, zero)) for name in _JOINT_KEYS if name != "placement"}
    return values, JointModel(placement=MotorInertia(placement), **triples)


def model_file_mapping(geometry: PumaGeometry, joints: JointModel) -> dict[str, Any]:
    """The model file's contents for ``geometry`` and ``joints`` (``model_from_mapping`` reads it back)."""
    return {
        "geometry": {name: float(value) for name, value in geometry._asdict().items()},
        "joints": {
            "motor_inertia": [float(v) for v in joints.motor_inertia],
            "placement": joints.placement.value,
            "viscous": [float(v) for v in joints.viscous],
            "coulomb": [float(v) for v in joints.coulomb],
            "extra_inertia": [float(v) for v in joints.extra_inertia],
        },
    }


def compile_model(geometry: PumaGeometry, joints: JointModel) -> mujoco.MjModel:
    """The planar PUMA of ``geometry`` with the prm's links and ``joints``' motor inertia and friction."""
    return pumasim_spec(str(MODEL_XML), joints, geometry=geometry).compile()


@cache
def _named(name: str) -> mujoco.MjModel:
    """The compiled named model, parsed once and shared: read it only (``load_robot_model`` copies it)."""
    return load_model() if name == "seed" else load_model(plant=Plant.PUMASIM)


def _shared(model: RobotModelName) -> mujoco.MjModel:
    """``model`` compiled: the shared named model itself (not to be edited), or a file's own model."""
    if isinstance(model, str) and model in ROBOT_MODELS:
        return _named(model)
    if not isinstance(model, (str, os.PathLike)):
        raise ValueError(f"robot model must be one of {list(ROBOT_MODELS)} or a model file path, got {model!r}")
    path = Path(model).expanduser()
    if not path.is_file():
        valid = f"one of {list(ROBOT_MODELS)} or a model file path"
        why = "a directory, not a file" if path.is_dir() else "no such file"
        raise ValueError(f"robot model must be {valid}, got {str(model)!r} ({why})")
    return compile_model(*model_from_mapping(read_yaml_file(path), str(path)))


def load_robot_model(model: RobotModelName) -> mujoco.MjModel:
    """The compiled robot model ``model``: ``"seed"``, ``"pumasim"`` or the path of a model file.
    Each call returns a model of its own, so a caller's edit (``set_payload``, ...) reaches no other
    caller: a named model is parsed once and copied (a deep copy, far cheaper than the parse)."""
    if isinstance(model, str) and model in ROBOT_MODELS:
        return copy.copy(_named(model))  # MjModel's copy is a deep one: no array is shared
    return _shared(model)  # a file's: compiled for this call


def robot_kinematics(model: RobotModelName) -> RobotKinematics:
    """The tip kinematics of the robot model ``model`` (see ``load_robot_model``), read without a copy."""
    return kinematics_of(_shared(model))
