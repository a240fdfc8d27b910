"""The controllers' own model of the arm: the planar chain's rigid-body dynamics over a batch.

Controllers compute M, Coriolis, gravity and friction from this model and never from the plant's
data, so a payload or friction change in the plant is a real mismatch.

Every parameter is read from a compiled ``MjModel`` (the XML stays the single source of truth):
masses, centres of mass, the inertias about the hinge axis, armature, gravity, friction. With all
hinges about the world y axis the arm is a planar chain, and the textbook dynamics are, per body b
of mass m_b, inertia I_b about its centre of mass, centre-of-mass Jacobian J_b (2 x 3, in the x-z
plane) and angular-velocity row u_b (ones up to the body's joint):

    M(q)          = sum_b m_b J_b^T J_b + I_b u_b^T u_b + diag(armature)
    C(q, dq) dq   = sum_b m_b J_b^T (J-dot_b dq)
    G(q)          = -sum_b m_b J_b^T g

Body b's centre of mass is a sum of segment vectors e_j = R(phi_j) d_j, one per joint j up to its
own, with phi = cumsum(q) the links' absolute angles and d_j the segment in joint j's frame (the
next joint's anchor, or the centre of mass itself). So J_b's column k is sum_{j >= k} dR/dphi d_j
and J-dot_b dq = -sum_j (dphi_j)^2 e_j, the centripetal accelerations. Tests check M and the bias
against MuJoCo's ``mj_fullM`` and ``mj_rne`` to 1e-12. ``python -m benchmarks.nominal_model``
compares the cost with one MuJoCo evaluation per env.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from puma_env.kinematics import suffix_sum
from puma_env.model import TIP_SITE, LinkLengths, joint_offsets, load_model, nominal_friction, torque_limits
from puma_env.model import link_lengths as model_link_lengths
from puma_env.validation import check_number

DEFAULT_FRICTION_SMOOTHING = 0.01
"""Default speed eps [rad/s] of the model's Coulomb friction, coulomb * tanh(dq / eps): 76 % of the level at eps."""

_HINGE_AXIS = np.array([0.0, 1.0, 0.0])  # every joint turns about world +y: the arm moves in x-z


def _batch3(value: np.ndarray, name: str, unit: str) -> np.ndarray:
    arr = np.asarray(value)
    real = arr.dtype.kind in "biuf"  # not a string, nor a complex number a cast would cut
    if not real or arr.ndim == 0 or arr.shape[-1] != 3 or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite with shape (3,) or (N, 3) [{unit}], got {value!r}")
    return arr.astype(float, copy=False)


def _state(q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """q and dq checked (``_batch3``), and their batch shapes broadcast against each other."""
    q, dq = _batch3(q, "q", "rad"), _batch3(dq, "dq", "rad/s")
    try:
        np.broadcast_shapes(q.shape, dq.shape)
    except ValueError:
        raise ValueError(f"q of shape {q.shape} and dq of shape {dq.shape} are not one batch of states") from None
    return q, dq


def _rotate(c: np.ndarray, s: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x, z) of R(phi) d for a hinge about +y: x' = c x + s z, z' = -s x + c z."""
    return c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]


class NominalModel:
    """Nominal dynamics of the planar PUMA at (q, dq) of shape (3,) or (N, 3).

    Args:
        model: the model to read; None loads ``puma_env.model.load_model()`` (nominal parameters).
            Its numbers are copied, so later in-place edits of it (``set_payload`` in a
            domain-randomized plant) do not reach the controller.
    """

    def __init__(self, model: mujoco.MjModel | None = None) -> None:
        if model is not None and not isinstance(model, mujoco.MjModel):
            raise ValueError(
                "model must be a mujoco.MjModel or None (puma_env.robot_model.load_robot_model builds one by name), "
                f"got {model!r}"
            )
        model = load_model() if model is None else copy.copy(model)
        if model.nq != 3 or model.nv != 3 or model.nu != 3:
            raise ValueError(
                f"the nominal model must have 3 joints and 3 actuators, got nq={model.nq}, nv={model.nv}, nu={model.nu}"
            )
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TIP_SITE) < 0:
            raise ValueError(f"the nominal model has no site {TIP_SITE!r}")
        self.model = model
        self.torque_limits = torque_limits(model)
        self.link_lengths: LinkLengths = model_link_lengths(model)
        # The tip is kinematics.forward(q + joint_offsets, link_lengths): 0 for the seed's chain, the
        # forearm offset's turn for the PUMA geometry (``puma_env.model.joint_offsets``).
        self.joint_offsets = joint_offsets(model)
        self.viscous, self.coulomb = nominal_friction(model)
        self.armature = model.dof_armature.copy()
        self._read_chain(model)

    def _read_chain(self, model: mujoco.MjModel) -> None:
        """Segment vectors, masses and axis inertias of the chain, from the model at q = 0."""
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        hinges = model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE
        if not hinges.all() or not np.allclose(data.xaxis, _HINGE_AXIS, atol=1e-12):
            raise ValueError(
                f"the nominal model must be a chain of hinges about world y, got axes {data.xaxis.tolist()}"
            )
        joint_of_body = np.full(model.nbody, -1)  # the last joint between a body and the world
        for body in range(1, model.nbody):
            own = np.flatnonzero(model.jnt_bodyid == body)
            joint_of_body[body] = own[-1] if own.size else joint_of_body[model.body_parentid[body]]
        for joint in range(model.njnt):
            body = model.jnt_bodyid[joint]
            if joint_of_body[model.body_parentid[body]] != joint - 1 or np.sum(model.jnt_bodyid == body) != 1:
                raise ValueError("the nominal model's joints must form one serial chain q1 -> q2 -> q3")
        bodies = [b for b in range(1, model.nbody) if joint_of_body[b] >= 0 and model.body_mass[b] > 0]
        plane = [0, 2]  # world x and z
        anchors = data.xanchor[:, plane]
        # d[b, j]: the segment of body b's centre of mass along joint j (zero beyond its own joint).
        segments = np.zeros((len(bodies), 3, 2))
        for row, body in enumerate(bodies):
            last = joint_of_body[body]
            segments[row, :last] = anchors[1 : last + 1] - anchors[:last]
            segments[row, last] = data.xipos[body, plane] - anchors[last]
        self._segments = segments
        self._row_masses = np.tile(model.body_mass[bodies], 2)  # one per row of the stacked x, z Jacobians
        # Inertia about the hinge axis through the centre of mass: a^T R diag(I) R^T a.
        axis_in_inertia_frame = np.einsum("bji,j->bi", data.ximat[bodies].reshape(-1, 3, 3), _HINGE_AXIS)
        axis_inertia = np.einsum("bi,bi->b", model.body_inertia[bodies] * axis_in_inertia_frame, axis_in_inertia_frame)
        moves = np.arange(3)[None, :] <= joint_of_body[bodies][:, None]  # u_b: joints that turn body b
        # The rotational part is constant in the plane: sum_b I_b u_b^T u_b + diag(armature).
        self._rotational_inertia = np.einsum("b,bi,bj->ij", axis_inertia, moves, moves) + np.diag(self.armature)
        self._gravity = model.opt.gravity[plane].copy()

    def chain_angles(self, q: np.ndarray) -> np.ndarray:
        """q + joint_offsets: the angles at which the seed-form kinematics of ``link_lengths`` give
        this model's tip (and its Jacobian, the same with respect to q)."""
        return q + self.joint_offsets

    def com_jacobians(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """x and z rows of every body's centre-of-mass Jacobian, shape (..., bodies, 3), and the
        segment vectors e_j (x and z parts, shape (..., bodies, 3))."""
        phi = np.cumsum(q, axis=-1)[..., None, :]  # absolute link angles, broadcast over bodies
        ex, ez = _rotate(np.cos(phi), np.sin(phi), self._segments)
        # dR/dphi d = (e_z, -e_x); column k sums the segments of joints j >= k.
        jac_x = suffix_sum(ez)
        jac_z = -suffix_sum(ex)
        return jac_x, jac_z, ex, ez

    def dynamics(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """M(q) [kg m^2], shape (..., 3, 3), and the bias C(q, dq) dq + G(q) [Nm], shape (..., 3).
        Inputs are trusted (the controllers check them); the accessors below validate."""
        jac_x, jac_z, ex, ez = self.com_jacobians(q)
        jac = np.concatenate([jac_x, jac_z], axis=-2)  # (..., 2 bodies, 3): x rows, then z rows
        omega_sq = np.cumsum(dq, axis=-1)[..., None, :] ** 2  # absolute link speeds squared
        # J-dot dq - g per body and axis: the centripetal accelerations minus gravity.
        accel_x = -(omega_sq * ex).sum(-1) - self._gravity[0]
        accel_z = -(omega_sq * ez).sum(-1) - self._gravity[1]
        accel = np.concatenate([accel_x, accel_z], axis=-1)
        jac_t = jac.swapaxes(-1, -2)
        mass = jac_t @ (self._row_masses[:, None] * jac) + self._rotational_inertia
        bias = (jac_t @ (self._row_masses * accel)[..., None])[..., 0]
        return mass, bias

    def mass_matrix_rate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """dM/dt = sum_b m_b (J-dot_b^T J_b + J_b^T J-dot_b) [kg m^2/s] at (q, dq), shape (..., 3, 3),
        with J-dot_b's column k = -sum_{j >= k} dphi_j e_j. A momentum observer needs it for
        C(q, dq)^T dq = dM/dt dq - C(q, dq) dq. Inputs are trusted, as ``dynamics``' (the observer
        calls it every step on the states its call checked)."""
        jac_x, jac_z, ex, ez = self.com_jacobians(q)
        omega = np.cumsum(dq, axis=-1)[..., None, :]
        jac = np.concatenate([jac_x, jac_z], axis=-2)
        jac_dot = -suffix_sum(np.concatenate([omega * ex, omega * ez], axis=-2))
        weighted = jac_dot.swapaxes(-1, -2) @ (self._row_masses[:, None] * jac)
        return weighted + weighted.swapaxes(-1, -2)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia M(q) [kg m^2], armature included, shape (..., 3, 3)."""
        q = _batch3(q, "q", "rad")
        return self.dynamics(q, np.zeros_like(q))[0]

    def bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis, centrifugal and gravity torques C(q, dq) dq + G(q) [Nm], shape (..., 3)."""
        return self.dynamics(*_state(q, dq))[1]

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques G(q) [Nm] (the bias at zero velocity)."""
        q = _batch3(q, "q", "rad")
        return self.dynamics(q, np.zeros_like(q))[1]

    def friction(self, dq: np.ndarray, smoothing: float = DEFAULT_FRICTION_SMOOTHING) -> np.ndarray:
        """Nominal friction torque viscous * dq + coulomb * tanh(dq / smoothing) [Nm].

        ``smoothing`` [rad/s] replaces sign(dq), which would chatter around zero velocity.
        """
        dq = _batch3(dq, "dq", "rad/s")
        smoothing = check_number("smoothing", smoothing, 0.0, strict=True, unit="rad/s")
        return self.viscous * dq + self.coulomb * np.tanh(dq / smoothing)
