"""Kinematics of the planar PUMA: the seed's DH chain (A1-A3) and the task frame.

Two frames (see ``docs/frames.png`` and ``docs/lab.md``, The two frames):

* **DH frame** of the seed (A1): x forward, y *down*; F(q) = (x, y, theta) with
  theta = q1 + q2 + q3 - pi/2 (A2), Jacobian ``jacobian_dh`` (A3).
* **Task frame** (the simulator's, used everywhere else): x forward, y *up*,
  alpha = q1 + q2 + q3 (0 = tool pointing up). x_task = x_DH, y_task = -y_DH,
  alpha = theta + pi/2, J_task = diag(1, -1, 1) J_DH.

All functions take q of shape (3,) or a batch (..., 3) [rad] and link lengths that default to
the model's (``puma_env.model.default_link_lengths()``).

Singularities (A4) are judged on the *translational* Jacobian (the x-y rows, as the sheet asks):
``classify`` says ``singular`` when its smallest singular value is below ``SINGULAR_SIGMA``
(1e-9 m/rad, numerically zero) and ``near singular`` below ``NEAR_SINGULAR_SIGMA`` (0.01 m/rad: a
joint speed of 1 rad/s moves the tip by less than 1 cm/s in the weakest direction). The full 3x3
Jacobian (with alpha) is exactly singular at both the seed's singular (pi/2, -pi/2, 0) and
near-singular (0, pi/2, 0.01) configurations: det J = L1 L2 cos(q2), zero at q2 = +-pi/2.

The ``*_puma`` functions are the same maps for the PUMA 560's own planar geometry (the course
simulator's, ``puma_env.puma560.PUMA560``: upper arm a2, forearm offset a3 turning with the elbow,
forearm d4, tool l3), which the seed's chain approximates with L1 = a2 + a3.
"""

from __future__ import annotations

from enum import Enum
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from puma_env.kinematics_inputs import ELBOWS, Elbow, Lengths, as_vec3, checked_lengths, length_array
from puma_env.model import LinkLengths
from puma_env.puma560 import PUMA560, PumaGeometry
from puma_env.validation import check_choice, check_real_array

SINGULAR_SIGMA = 1e-9  # m/rad
NEAR_SINGULAR_SIGMA = 0.01  # m/rad
REACH_TOLERANCE = 1e-12  # m: how far out of reach (rounding) ``inverse`` still solves a pose, on the edge


class Singularity(str, Enum):
    """A4's verdicts: SINGULAR (min_singular_value < SINGULAR_SIGMA), NEAR_SINGULAR (< NEAR_SINGULAR_SIGMA), REGULAR."""

    REGULAR = "regular"
    NEAR_SINGULAR = "near singular"
    SINGULAR = "singular"


def _running_sum(a: np.ndarray) -> np.ndarray:
    """out[..., k] = sum_{j <= k} a[..., j], as ``cumsum`` (whose wrapper costs more on a 3-vector)."""
    return np.add.accumulate(a, axis=-1)


# --- the seed's DH chain (A1-A3) -------------------------------------------------------------


def _dh(theta: np.ndarray, a: float) -> np.ndarray:
    """Craig's modified DH transform with alpha = 0 and d = 0 (A1), batched over theta."""
    c, s = np.cos(theta), np.sin(theta)
    t = np.zeros((*theta.shape, 4, 4))
    t[..., 0, 0], t[..., 0, 1], t[..., 0, 3] = c, -s, a
    t[..., 1, 0], t[..., 1, 1] = s, c
    t[..., 2, 2] = t[..., 3, 3] = 1.0
    return t


def dh_transforms(
    q: ArrayLike, lengths: Lengths | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The seed's adjacent transforms 0->1, 1->2, 2->3, 3->E (A1), each of shape (..., 4, 4)."""
    q = as_vec3(q, "q")
    l1, l2, l3 = checked_lengths(lengths)
    zero = np.zeros(q.shape[:-1])
    return _dh(q[..., 0], 0.0), _dh(q[..., 1] - np.pi / 2, l1), _dh(q[..., 2], l2), _dh(zero, l3)


def base_to_tool(q: ArrayLike, lengths: Lengths | None = None) -> np.ndarray:
    """0->E, the product of the four A1 transforms, shape (..., 4, 4)."""
    t01, t12, t23, t3e = dh_transforms(q, lengths)
    return t01 @ t12 @ t23 @ t3e


def forward_dh(q: ArrayLike, lengths: Lengths | None = None) -> np.ndarray:
    """The seed's F(q) = (x, y, theta) in the DH frame (A2)."""
    q = as_vec3(q, "q")
    l1, l2, l3 = checked_lengths(lengths)
    q1, q12, q123 = q[..., 0], q[..., 0] + q[..., 1], q.sum(axis=-1)
    x = np.cos(q1) * l1 + np.sin(q12) * l2 + np.sin(q123) * l3
    y = np.sin(q1) * l1 - np.cos(q12) * l2 - np.cos(q123) * l3
    return np.stack((x, y, q123 - np.pi / 2), axis=-1)


def jacobian_dh(q: ArrayLike, lengths: Lengths | None = None) -> np.ndarray:
    """dF/dq of the seed's F (A3), shape (..., 3, 3)."""
    return _TASK_TO_DH[:, None] * jacobian(q, lengths)


_TASK_TO_DH = np.array([1.0, -1.0, 1.0])  # diag(1, -1, 1) maps task rows to DH rows and back


# --- the task frame ---------------------------------------------------------------------------


# Link k's vector in the task frame is L_k (sin psi_k, cos psi_k), psi_k its angle from the upright
# y axis, clockwise. From the absolute link angles phi_k = q1 + ... + qk, psi = phi + (pi/2, 0, 0):
# the seed's -pi/2 at joint 2 (A1) lays the upper arm at L1 (cos phi_1, -sin phi_1).
_UPPER_ARM_TURN = np.array([np.pi / 2, 0.0, 0.0])  # rad


def suffix_sum(a: np.ndarray) -> np.ndarray:
    """out[..., k] = sum_{j >= k} a[..., j] along the last axis: joint k moves every link (and
    centre of mass) from its own on, so a chain Jacobian's column k sums the terms of j >= k."""
    return _running_sum(a[..., ::-1])[..., ::-1]


class _Chain(NamedTuple):
    """The link angles of one q (or a batch): the tip is sum_k L_k (sin psi_k, cos psi_k)."""

    phi: np.ndarray  # (..., 3) absolute link angles q1, q1 + q2, q1 + q2 + q3 [rad]
    sin: np.ndarray  # (..., 3) sin psi
    cos: np.ndarray  # (..., 3) cos psi
    lengths: np.ndarray  # (3,) L1, L2, L3 [m]


def _chain(q: ArrayLike, lengths: Lengths | None, check: bool = True) -> _Chain:
    """The chain at q (checked unless ``check`` is False)."""
    phi = _running_sum(as_vec3(q, "q") if check else q)
    psi = phi + _UPPER_ARM_TURN
    return _Chain(phi, np.sin(psi), np.cos(psi), length_array(lengths))


def _pose(chain: _Chain) -> np.ndarray:
    """The tip (x, y, alpha) = (sum_k L_k sin psi_k, sum_k L_k cos psi_k, phi_3)."""
    pose = np.empty(chain.phi.shape)
    np.vecdot(chain.sin, chain.lengths, out=pose[..., 0])
    np.vecdot(chain.cos, chain.lengths, out=pose[..., 1])
    pose[..., 2] = chain.phi[..., 2]
    return pose


def _jacobian(chain: _Chain) -> np.ndarray:
    """Link k's vector turns with every joint j <= k: d(x, y)/dq_j = sum_{k >= j} L_k (cos psi_k, -sin psi_k)."""
    jac = np.empty((*chain.phi.shape[:-1], 3, 3))
    jac[..., 0, :] = suffix_sum(chain.lengths * chain.cos)
    jac[..., 1, :] = -suffix_sum(chain.lengths * chain.sin)
    jac[..., 2, :] = 1.0
    return jac


def _jacobian_dot(chain: _Chain, omega: np.ndarray) -> np.ndarray:
    """d/dt of ``_jacobian`` at absolute link rates omega = d(psi)/dt."""
    # d/dt of the link vectors' x and y parts, L_k (sin psi_k, cos psi_k)
    rate_x, rate_y = chain.lengths * chain.cos * omega, -chain.lengths * chain.sin * omega
    jd = np.zeros((*rate_x.shape[:-1], 3, 3))
    jd[..., 0, :] = suffix_sum(rate_y)
    jd[..., 1, :] = -suffix_sum(rate_x)
    return jd


def _velocity(chain: _Chain, omega: np.ndarray) -> np.ndarray:
    """J dq = the tip's velocity, sum_k L_k omega_k (cos psi_k, -sin psi_k), and alpha-dot = omega_3."""
    velocity = np.empty(omega.shape)
    np.vecdot(chain.cos * omega, chain.lengths, out=velocity[..., 0])
    np.vecdot(-chain.sin * omega, chain.lengths, out=velocity[..., 1])
    velocity[..., 2] = omega[..., 2]
    return velocity


def _jdot_dq(chain: _Chain, omega: np.ndarray) -> np.ndarray:
    """J-dot dq: the tip's acceleration when the joints do not accelerate, the links' centripetal
    terms -sum_k omega_k^2 (link vector k) (alpha's row of J is constant: 0)."""
    minus_omega_sq = -(omega * omega)
    acceleration = np.zeros(omega.shape)
    np.vecdot(chain.sin * minus_omega_sq, chain.lengths, out=acceleration[..., 0])
    np.vecdot(chain.cos * minus_omega_sq, chain.lengths, out=acceleration[..., 1])
    return acceleration


def forward(q: ArrayLike, lengths: Lengths | None = None) -> np.ndarray:
    """Tool-tip pose (x, y, alpha) in the task frame [m, m, rad]."""
    return _pose(_chain(q, lengths))


def jacobian(q: ArrayLike, lengths: Lengths | None = None) -> np.ndarray:
    """d(x, y, alpha)/dq in the task frame, shape (..., 3, 3)."""
    return _jacobian(_chain(q, lengths))


def _link_rates(dq: ArrayLike, check: bool, chain: _Chain) -> np.ndarray:
    """omega = (dq1, dq1 + dq2, dq1 + dq2 + dq3): the absolute link rates [rad/s] (dq checked to
    broadcast with the chain's q unless ``check`` is False)."""
    if check:
        dq = as_vec3(dq, "dq")
        try:
            shape = np.broadcast_shapes(chain.phi.shape, dq.shape)
        except ValueError:
            raise ValueError(
                f"q and dq must have shapes that broadcast, got {chain.phi.shape} and {dq.shape}"
            ) from None
        return np.broadcast_to(_running_sum(dq), shape)  # the rates of every q of a batch
    return _running_sum(dq)


def forward_and_velocity(
    q: ArrayLike, dq: ArrayLike, lengths: Lengths | None = None, *, check: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Tool-tip pose (x, y, alpha) and its velocity J(q) dq, each (..., 3), from one set of sines and
    cosines (the env's every step); ``check=False`` skips the input checks (finite float arrays)."""
    chain = _chain(q, lengths, check)
    return _pose(chain), _velocity(chain, _link_rates(dq, check, chain))


def jacobian_dot(q: ArrayLike, dq: ArrayLike, lengths: Lengths | None = None) -> np.ndarray:
    """dJ/dt for joint velocities dq [rad/s], shape (..., 3, 3); J-dot times dq is the tip's
    velocity-product acceleration that operational space control cancels."""
    chain = _chain(q, lengths)
    return _jacobian_dot(chain, _link_rates(dq, True, chain))


def forward_jacobian_and_jdot_dq(
    q: ArrayLike, dq: ArrayLike, lengths: Lengths | None = None, *, check: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``forward(q)``, ``jacobian(q)`` and ``jacobian_dot(q, dq) @ dq`` (the velocity-product
    acceleration J-dot dq that operational space control cancels, without forming J-dot), from one
    set of sines and cosines; ``check`` as in ``forward_and_velocity``."""
    chain = _chain(q, lengths, check)
    return _pose(chain), _jacobian(chain), _jdot_dq(chain, _link_rates(dq, check, chain))


def wrap_angle(angle: ArrayLike) -> np.ndarray:
    """Angles wrapped to [-pi, pi) [rad]."""
    return (check_real_array("angle", angle) + np.pi) % (2.0 * np.pi) - np.pi


def _within_a_turn(angle: np.ndarray) -> np.ndarray:
    """``wrap_angle`` of the angles outside [-pi, pi) only (its two additions would round the others)."""
    return np.where((angle >= -np.pi) & (angle < np.pi), angle, wrap_angle(angle))


# --- the wrist centre and the arm's reach: where L1 and L2 must put the wrist for a pose ------------


def _wrist(pose: np.ndarray, l3: float) -> tuple[np.ndarray, np.ndarray]:
    alpha = pose[..., 2]
    return pose[..., 0] - l3 * np.sin(alpha), pose[..., 1] - l3 * np.cos(alpha)


def _margin(distance: np.ndarray, l1: float, l2: float) -> np.ndarray:
    return np.minimum(l1 + l2 - distance, distance - abs(l1 - l2))


def wrist_distance(x: ArrayLike, lengths: Lengths | None = None) -> np.ndarray:
    """The distance r [m] from the shoulder of the wrist centre x - L3 (sin alpha, cos alpha) of task
    poses (x, y, alpha), shape (...)."""
    return np.hypot(*_wrist(as_vec3(x, "x"), checked_lengths(lengths)[2]))


def reach_margin(distance: ArrayLike, lengths: Lengths | None = None) -> np.ndarray:
    """min(L1 + L2 - r, r - |L1 - L2|) [m] of wrist distances r: how far inside the arm's reach they
    lie, negative out of it (``inverse`` refuses a pose below -``REACH_TOLERANCE``)."""
    l1, l2, _ = checked_lengths(lengths)
    return _margin(check_real_array("distance", distance), l1, l2)


def inverse(x: ArrayLike, elbow: Elbow = "down", lengths: Lengths | None = None) -> np.ndarray:
    """Closed-form inverse kinematics of a task pose (x, y, alpha) [m, m, rad].

    ``elbow="down"`` is the branch of the lab's approach configuration q = (0.096, 0.967, -1.061)
    (q2 < pi/2: the elbow lies below the line from shoulder to wrist); ``"up"`` the other one
    (q2 > pi/2). q1 and q3 are in [-pi, pi), where the joint ranges lie, so a reachable
    configuration comes back as itself; the tool angle of ``forward`` of the result equals alpha up
    to a whole turn. Raises ``ValueError`` saying by how many millimetres a target is out of reach.
    """
    check_choice("elbow", elbow, ELBOWS)
    pose = as_vec3(x, "x")
    l1, l2, l3 = checked_lengths(lengths)
    if l1 <= 0.0 or l2 <= 0.0:  # the elbow's cosine divides by L1 L2
        raise ValueError(f"inverse kinematics needs L1 > 0 and L2 > 0 [m], got lengths {lengths!r}")
    alpha = pose[..., 2]
    wx, wy = _wrist(pose, l3)
    r = np.hypot(wx, wy)
    excess = -_margin(r, l1, l2)
    if np.any(excess > REACH_TOLERANCE):
        # Name only the worst target: a whole path in the message would bury the number.
        flat = int(np.argmax(excess))
        worst = float(excess.flat[flat])
        where = (
            "" if excess.ndim == 0 else f" (batch index {tuple(int(i) for i in np.unravel_index(flat, excess.shape))})"
        )
        raise ValueError(
            f"target {pose.reshape(-1, 3)[flat].tolist()}{where} is out of reach by {worst * 1e3:.3f} mm "
            f"(wrist distance must lie in [{abs(l1 - l2):.4f}, {l1 + l2:.4f}] m)"
        )
    cos_elbow = np.clip((r**2 - l1**2 - l2**2) / (2 * l1 * l2), -1.0, 1.0)
    # theta2 is the forearm's angle relative to the upper arm, counter-clockwise: pi/2 - q2.
    theta2 = np.arccos(cos_elbow) * (1.0 if elbow == "down" else -1.0)
    phi1 = np.arctan2(wy, wx) - np.arctan2(l2 * np.sin(theta2), l1 + l2 * np.cos(theta2))
    q1 = _within_a_turn(-phi1)  # a difference of two arctan2 spans two turns
    q2 = np.pi / 2 - theta2
    q3 = _within_a_turn(alpha - q1 - q2)
    return np.stack([q1, q2, q3], axis=-1)


# --- singularities (A4) -----------------------------------------------------------------------


def _translational_singular_values(q: ArrayLike, lengths: Lengths | None = None) -> np.ndarray:
    return np.linalg.svd(jacobian(q, lengths)[..., :2, :], compute_uv=False)


def manipulability(q: ArrayLike, lengths: Lengths | None = None) -> np.ndarray | float:
    """Yoshikawa's measure sqrt(det(J_t J_t^T)) of the translational Jacobian [m^2/rad^2]."""
    sv = _translational_singular_values(q, lengths)
    out = sv[..., 0] * sv[..., 1]
    return float(out) if out.ndim == 0 else out


def condition_number(q: ArrayLike, lengths: Lengths | None = None) -> np.ndarray | float:
    """sigma_max / sigma_min of the translational Jacobian (inf where ``classify`` says singular)."""
    sv = _translational_singular_values(q, lengths)
    regular = sv[..., 1] >= SINGULAR_SIGMA
    out = np.where(regular, sv[..., 0] / np.where(regular, sv[..., 1], 1.0), np.inf)
    return float(out) if out.ndim == 0 else out


def min_singular_value(q: ArrayLike, lengths: Lengths | None = None) -> np.ndarray | float:
    """Smallest singular value of the translational Jacobian [m/rad]."""
    out = _translational_singular_values(q, lengths)[..., 1]
    return float(out) if out.ndim == 0 else out


def classify(q: ArrayLike, lengths: Lengths | None = None) -> Singularity:
    """regular / near singular / singular for one configuration (thresholds in the module doc)."""
    q = as_vec3(q, "q")
    if q.shape != (3,):
        raise ValueError(f"classify takes one configuration of shape (3,), got shape {q.shape}")
    sigma = min_singular_value(q, lengths)
    if sigma < SINGULAR_SIGMA:
        return Singularity.SINGULAR
    if sigma < NEAR_SINGULAR_SIGMA:
        return Singularity.NEAR_SINGULAR
    return Singularity.REGULAR


# --- the PUMA 560's own planar geometry (the course simulator's) -------------------------------
# x = a2 c1 + a3 c12 + d4 s12 + l3 s123,  y = -a2 s1 - a3 s12 + d4 c12 + l3 c123,  alpha = q1 + q2 + q3.
# The offset a3 turns with the elbow: the forearm is a link hypot(a3, d4) turned by delta = atan2(a3, d4),
# the seed's chain with lengths (a2, hypot(a3, d4), l3) at q + (0, delta, -delta). The seed's
# L1 = a2 + a3 folds the offset into the upper arm, exact only at q2 = 0.


def puma_chain(geometry: PumaGeometry = PUMA560) -> tuple[LinkLengths, np.ndarray]:
    """(lengths, joint offset) of the seed-form chain equal to ``geometry``: forward(q + offset, lengths)."""
    values = np.asarray(geometry, dtype=float)
    if values.shape != (4,) or not np.all(np.isfinite(values)) or values[0] < 0 or values[2] <= 0 or values[3] < 0:
        raise ValueError(f"geometry must be finite (a2 >= 0, a3, d4 > 0, l3 >= 0) [m], got {geometry!r}")
    a2, a3, d4, l3 = values.tolist()
    delta = float(np.arctan2(a3, d4))
    return LinkLengths(a2, float(np.hypot(a3, d4)), l3), np.array([0.0, delta, -delta])


def forward_puma(q: ArrayLike, geometry: PumaGeometry = PUMA560) -> np.ndarray:
    """Tool-tip pose (x, y, alpha) in the task frame of the PUMA geometry [m, m, rad]."""
    lengths, offset = puma_chain(geometry)
    return forward(as_vec3(q, "q") + offset, lengths)


def puma_tip_regressor(q: ArrayLike) -> np.ndarray:
    """d(x, y)/d(a2, a3, d4, l3) of ``forward_puma`` at q, shape (..., 2, 4): the tip is linear in the
    geometry, (x, y) = this @ (a2, a3, d4, l3), which a fit of the lengths regresses on."""
    q = as_vec3(q, "q")
    q1, q12, q123 = q[..., 0], q[..., 0] + q[..., 1], q.sum(axis=-1)
    x_row = np.stack((np.cos(q1), np.cos(q12), np.sin(q12), np.sin(q123)), axis=-1)
    y_row = np.stack((-np.sin(q1), -np.sin(q12), np.cos(q12), np.cos(q123)), axis=-1)
    return np.stack((x_row, y_row), axis=-2)


def jacobian_puma(q: ArrayLike, geometry: PumaGeometry = PUMA560) -> np.ndarray:
    """d(x, y, alpha)/dq of ``forward_puma``, shape (..., 3, 3)."""
    lengths, offset = puma_chain(geometry)
    return jacobian(as_vec3(q, "q") + offset, lengths)


def jacobian_dot_puma(q: ArrayLike, dq: ArrayLike, geometry: PumaGeometry = PUMA560) -> np.ndarray:
    """dJ/dt of ``jacobian_puma`` for joint velocities dq [rad/s], shape (..., 3, 3)."""
    lengths, offset = puma_chain(geometry)
    return jacobian_dot(as_vec3(q, "q") + offset, dq, lengths)


def inverse_puma(x: ArrayLike, elbow: Elbow = "down", geometry: PumaGeometry = PUMA560) -> np.ndarray:
    """Closed-form inverse of ``forward_puma``; the branches and errors are those of ``inverse``
    ("down": the forearm's angle from the upper arm's normal, q2 + delta, below pi/2)."""
    lengths, offset = puma_chain(geometry)
    return inverse(x, elbow=elbow, lengths=lengths) - offset
