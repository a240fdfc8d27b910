"""The controllers' own model of the arm: nominal parameters, its own scratch ``MjData``.

Controllers compute M, Coriolis, gravity and friction from this model and never from the plant's
data, so a payload or friction change in the plant is a real mismatch.

The lean pipeline ``update`` runs only the MuJoCo stages the terms need (about 7 us):
``mj_kinematics`` -> ``mj_comPos`` (-> ``mj_crb`` + ``mj_fullM`` for the dense inertia, armature
included) -> ``mj_comVel`` -> ``mj_rne`` with ``flg_acc=0``, which is Coriolis + centrifugal + gravity,
the same numbers as ``mj_forward``'s ``qfrc_bias`` at about half the cost (``mj_forward`` also runs
collision, constraints, actuation and passive forces). The task-frame kinematics are in
``controllers.planar`` (the formulas of ``puma_env.kinematics``) with this model's link lengths.
"""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np

from puma_env.model import TIP_SITE, LinkLengths, load_model, nominal_friction, torque_limits
from puma_env.model import link_lengths as model_link_lengths

DEFAULT_FRICTION_SMOOTHING = 0.01  # rad/s: tanh(dq / eps) reaches 76 % of the Coulomb level at eps

_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)


def _vec3(value: np.ndarray, name: str, unit: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 3 finite values [{unit}], got {value!r}")
    return arr


class NominalModel:
    """Nominal dynamics of the planar PUMA at a given (q, dq).

    Args:
        model: the model to use; None loads ``puma_env.model.load_model()`` (nominal parameters).
            A passed model is copied, so later in-place edits of it (``set_payload`` in a
            domain-randomized plant) do not reach the controller.
    """

    def __init__(self, model: mujoco.MjModel | None = None) -> None:
        model = load_model() if model is None else copy.copy(model)
        if model.nq != 3 or model.nv != 3 or model.nu != 3:
            raise ValueError(
                f"the nominal model must have 3 joints and 3 actuators, got nq={model.nq}, nv={model.nv}, nu={model.nu}"
            )
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE) < 0:
            raise ValueError(f"the nominal model has no site {TIP_SITE!r}")
        self.model = model
        self.data = mujoco.MjData(model)
        self.torque_limits = torque_limits(model)
        self.link_lengths: LinkLengths = model_link_lengths(model)
        self.viscous, self.coulomb = nominal_friction(model)
        # Views into the scratch data and preallocated outputs for the per-call path.
        self._qpos = self.data.qpos
        self._qvel = self.data.qvel
        self.mass = np.zeros((3, 3))  # after update(inertia=True): dense M [kg m^2]
        self.qfrc_bias = np.zeros(3)  # after update: C(q, dq) dq + G(q) [Nm]

    def update(self, q: np.ndarray, dq: np.ndarray, *, inertia: bool) -> None:
        """Evaluate the model at (q, dq) into ``qfrc_bias`` (and ``mass``): buffers that the next
        call overwrites. ``dq = 0`` gives gravity alone. Inputs are trusted (the controllers check
        them); the accessors below validate."""
        m, d = self.model, self.data
        self._qpos[:] = q
        self._qvel[:] = dq
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        if inertia:
            mujoco.mj_crb(m, d)
            mujoco.mj_fullM(m, d, self.mass)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 0, self.qfrc_bias)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Dense joint-space inertia M(q) [kg m^2], armature included (a fresh array)."""
        q = _vec3(q, "q", "rad")
        self.update(q, _ZERO3, inertia=True)
        return self.mass.copy()

    def bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis, centrifugal and gravity torques C(q, dq) dq + G(q) [Nm]."""
        q, dq = _vec3(q, "q", "rad"), _vec3(dq, "dq", "rad/s")
        self.update(q, dq, inertia=False)
        return self.qfrc_bias.copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques G(q) [Nm] (the bias at zero velocity)."""
        q = _vec3(q, "q", "rad")
        self.update(q, _ZERO3, inertia=False)
        return self.qfrc_bias.copy()

    def friction(self, dq: np.ndarray, smoothing: float = DEFAULT_FRICTION_SMOOTHING) -> np.ndarray:
        """Nominal friction torque viscous * dq + coulomb * tanh(dq / smoothing) [Nm].

        ``smoothing`` [rad/s] replaces sign(dq), which would chatter around zero velocity.
        """
        dq = _vec3(dq, "dq", "rad/s")
        if not math.isfinite(smoothing) or smoothing <= 0:
            raise ValueError(f"smoothing must be a finite speed > 0 [rad/s], got {smoothing!r}")
        return self.viscous * dq + self.coulomb * np.tanh(dq / smoothing)
