"""The PUMA 560 of the course simulator's ``puma560.prm``, unlumped: its geometry and links.

Two models are built from the table below:

* ``full_chain_spec()``: the whole 6-joint PUMA arm, one MuJoCo body per PUMA link, placed by the
  file's (modified, Craig) DH rows. It is the reference: with joints 1, 4 and 6 held at zero, its
  joint-space mass matrix and gravity torque restricted to joints 2, 3, 5 are the planar arm's.
* ``pumasim_spec()``: the planar plant of ``load_model(plant="pumasim")``. The default plant's XML,
  moved to the PUMA's own planar geometry (upper arm a2, then a forearm offset a3 that turns with
  the elbow, then d4 to the wrist centre, then the tool) and with each PUMA link as its own body
  (no lumping), so that it equals the frozen full chain exactly (a test checks the two).

Every number is from ``puma560.prm`` (see ``puma_env.provenance`` for the per-joint rows of motor
inertia and friction) except the wrist's DH twists alpha4 = -pi/2, alpha5 = +pi/2 and the zero a and d
of rows 5 and 6, which are the PUMA's usual spherical wrist: they only decide which way the wrist
frames point, and links 4, 5, 6 and the gripper are symmetric about their own z (Ixx = Iyy), so the
planar dynamics do not depend on them. Link 1 (the base column, turning about the frozen joint 1)
never moves in the planar mode and has no row here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from typing import NamedTuple

import mujoco
import numpy as np


class PumaGeometry(NamedTuple):
    """The PUMA 560's planar geometry [m]: upper arm a2, forearm offset a3 (along the upper arm at
    q2 = 0, turning with the elbow), forearm d4 (elbow to wrist centre), tool l3 (wrist centre to tip).

    x = a2 c1 + a3 c12 + d4 s12 + l3 s123,  y = -a2 s1 - a3 s12 + d4 c12 + l3 c123,  alpha = q1 + q2 + q3
    """

    a2: float
    a3: float
    d4: float
    l3: float


# puma560.prm DH rows: a of joint 3 (0.4318), a and d of joint 4 (-0.0203, 0.4331); the tool: 0.06 m
# gripper offset + 0.1 m tip offset (the default plant's L3).
PUMA560 = PumaGeometry(a2=0.4318, a3=-0.0203, d4=0.4331, l3=0.16)


@dataclass(frozen=True)
class DHRow:
    """Craig's modified DH row of PUMA joint i: alpha_{i-1} [rad], a_{i-1} [m], d_i [m]."""

    alpha: float
    a: float
    d: float


# Joints 1..6. Rows 2-4 are puma560.prm's; rows 5 and 6 the spherical wrist (see the module doc).
DH_ROWS = (
    DHRow(0.0, 0.0, 0.0),
    DHRow(-np.pi / 2, 0.0, 0.2435),
    DHRow(0.0, PUMA560.a2, -0.0934),
    DHRow(np.pi / 2, PUMA560.a3, PUMA560.d4),
    DHRow(-np.pi / 2, 0.0, 0.0),
    DHRow(np.pi / 2, 0.0, 0.0),
)


@dataclass(frozen=True)
class LinkRow:
    """A puma560.prm link row in the link's own DH frame: mass [kg], com [m], Ixx, Iyy, Izz [kg m^2]
    about the com."""

    name: str
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]


LINKS = {
    2: LinkRow("puma_link2", 17.40, (0.068, 0.006, -0.016), (0.130, 0.524, 0.539)),
    3: LinkRow("puma_link3", 6.04, (0.0, -0.143, 0.014), (0.192, 0.0154, 0.212)),
    4: LinkRow("puma_link4", 0.82, (0.0, 0.0, -0.019), (0.0018, 0.0018, 0.0013)),
    5: LinkRow("puma_link5", 0.34, (0.0, 0.0, 0.0), (0.0003, 0.0003, 0.0004)),
    6: LinkRow("puma_link6", 0.09, (0.0, 0.0, 0.032), (0.00015, 0.00015, 0.00004)),
}
# The end effector (gripper) row, in frame 6: 0.05 m beyond a 0.06 m offset along the tool axis.
GRIPPER = LinkRow("gripper", 0.20, (0.0, 0.0, 0.06 + 0.05), (0.01, 0.01, 0.02))
TOOL_TIP = 0.06 + 0.1  # m along z6
# The prm's Imotor of PUMA joints 2, 3, 5 (planar q1, q2, q3), already reflected to the joint [kg m^2].
MOTOR_INERTIA = (4.710, 0.830, 0.179)
PLANAR_JOINTS = (2, 3, 5)  # PUMA joints of planar q1, q2, q3; joints 1, 4, 6 are frozen at 0


class MotorInertia(str, Enum):
    """How a motor's inertia (``puma560.prm``'s Imotor, already reflected to the joint) moves.

    * ``armature``: a rotor turning with the joint's own angle (MuJoCo joint ``armature``): it adds
      to the joint's diagonal entry of the mass matrix only. The default plant's reading.
    * ``link``: a rotor rigid with the link it drives, turning with the link's absolute angle: it
      adds to that link's own inertia about the joint axis, so it couples into every joint below it
      (M_jk gains Imotor_i for all j, k <= i). The course simulator's, as its log shows.
    """

    ARMATURE = "armature"
    LINK = "link"


@dataclass(frozen=True)
class JointModel:
    """Per planar joint: motor inertia [kg m^2] and where it acts, viscous friction [Nm s/rad]
    (MuJoCo ``damping``), Coulomb friction [Nm] (MuJoCo ``frictionloss``, one level for sticking
    and sliding)."""

    motor_inertia: tuple[float, float, float]
    placement: MotorInertia
    viscous: tuple[float, float, float]
    coulomb: tuple[float, float, float]
    extra_inertia: tuple[float, float, float] = (0.0, 0.0, 0.0)  # kg m^2 on each link's axis


# The course simulator's joints as its step log determines them: the prm's motor inertias, applied
# on the links; viscous and Coulomb friction and an extra inertia on the upper arm fitted to the log's
# rise (equation error: tau - M(q) ddq - G(q) against dq and sign(dq)), checked on its settling:
# ``python -m benchmarks.pumasim fit`` computes these numbers (a test keeps the two equal).
PUMASIM_JOINTS = JointModel(
    motor_inertia=MOTOR_INERTIA,
    placement=MotorInertia.LINK,
    viscous=(20.63, 11.21, 0.898),
    coulomb=(8.21, 2.174, 0.238),
    extra_inertia=(0.583, 0.0, 0.0),
)
PLANAR_BODIES = ("upper_arm", "forearm", "wrist")
PLANAR_JOINT_NAMES = ("q1", "q2", "q3")


def physical_inertia(inertia: tuple[float, float, float]) -> list[float]:
    """Principal moments (I1, I2, I3) with I3 the one about the planar joint axis, made physical.

    Link 3's row breaks the triangle inequality of principal moments (0.192 + 0.0154 < 0.212), which
    MuJoCo rejects. Only the moment about the joint axis moves the planar arm (joints 2, 3, 5 are
    parallel to every link's z): raise the smaller of I1, I2 just enough to make the body physical
    (I3 untouched). The one fix of the prm's rows: here per PUMA link (z last), in
    ``puma_env.provenance`` on the lumped forearm (along, across, axis)."""
    ixx, iyy, izz = inertia
    if ixx + iyy < izz:
        if ixx < iyy:
            ixx = izz - iyy
        else:
            iyy = izz - ixx
    return [ixx, iyy, izz]


def _dh_frame(row: DHRow) -> tuple[np.ndarray, np.ndarray]:
    """Position and quaternion of frame i in frame i-1 at theta_i = 0: Rx(alpha) Tx(a) Tz(d)."""
    c, s = np.cos(row.alpha / 2), np.sin(row.alpha / 2)
    quat = np.array([c, s, 0.0, 0.0])
    # Tz(d) after Rx(alpha): z_i in frame i-1 is (0, -sin alpha, cos alpha).
    pos = np.array([row.a, -np.sin(row.alpha) * row.d, np.cos(row.alpha) * row.d])
    return pos, quat


def full_chain_spec() -> mujoco.MjSpec:
    """The PUMA chain from the base column on (hinges ``j2`` .. ``j6`` about each link's z; joint 1
    is frozen for good: link 1 is the world, x forward, z up), gravity 9.81 m/s^2 down, no motor
    inertia or friction: rigid-body dynamics only. Site ``tip`` is the tool tip. With j4 = j6 = 0,
    planar (q1, q2, q3) = (j2, j3, j5)."""
    spec = mujoco.MjSpec()
    spec.compiler.autolimits = True
    spec.option.gravity = [0.0, 0.0, -9.81]
    parent = spec.worldbody
    # Frame 1 is the world at theta1 = 0 (row 1 is the identity). Link 1 turns only about joint 1,
    # so it has no body here: its row never enters the planar joints' dynamics.
    for joint in range(2, 7):
        pos, quat = _dh_frame(DH_ROWS[joint - 1])
        link = LINKS[joint]
        body = parent.add_body(name=link.name, pos=pos, quat=quat)
        body.add_joint(name=f"j{joint}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
        body.mass, body.ipos, body.inertia = link.mass, list(link.com), physical_inertia(link.inertia)
        body.explicitinertial = True
        parent = body
    gripper = parent.add_body(name=GRIPPER.name)
    gripper.mass, gripper.ipos, gripper.inertia = GRIPPER.mass, list(GRIPPER.com), list(GRIPPER.inertia)
    gripper.explicitinertial = True
    gripper.add_site(name="tip", pos=[0.0, 0.0, TOOL_TIP])
    return spec


def planar_mass_and_gravity(model: mujoco.MjModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(M, G) of the frozen full chain at planar q: the 3x3 block of joints 2, 3, 5 of the 5x5 mass
    matrix, and their gravity torque, with joints 4 and 6 at zero."""
    data = mujoco.MjData(model)
    dofs = [j - 2 for j in PLANAR_JOINTS]
    data.qpos[dofs] = q
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    return full[np.ix_(dofs, dofs)], data.qfrc_bias[dofs].copy()


def pumasim_spec(
    xml_path: str,
    joints: JointModel = PUMASIM_JOINTS,
    links: Mapping[int, LinkRow] = LINKS,
    geometry: PumaGeometry = PUMA560,
) -> mujoco.MjSpec:
    """The default plant's MJCF (``xml_path``) with the PUMA's planar ``geometry`` (the prm's by
    default) and ``links`` (PUMA links 2-6 by joint number; the prm's by default), and ``joints``'
    motor inertia and friction.

    Every planar body frame is the PUMA link frame turned so that (DH x, y, z) = (world x, -z, y) at
    q = 0; links 4, 6 and the gripper ride, without a joint, on the body they are rigid with.
    """
    spec = mujoco.MjSpec.from_file(xml_path)
    spec.modelname = "puma560_pumasim"
    g = geometry
    upper, fore, wrist = spec.body("upper_arm"), spec.body("forearm"), spec.body("wrist")
    fore.pos = [g.a2, 0.0, 0.0]
    wrist.pos = [g.a3, 0.0, g.d4]
    spec.geom("upper_arm").fromto = [0.0, 0.0, 0.0, g.a2, 0.0, 0.0]
    spec.geom("forearm").fromto = [0.0, 0.0, 0.0, g.a3, 0.0, g.d4]
    spec.geom("tool").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, g.l3]
    spec.site("tip").pos = [0.0, 0.0, g.l3]
    spec.body("payload").pos = [0.0, 0.0, g.l3]

    def place(
        body: mujoco.MjsBody,
        link: LinkRow,
        frame_to_body: np.ndarray,
        origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        body.mass = link.mass
        body.ipos = list(np.asarray(origin) + frame_to_body @ np.asarray(link.com))
        body.inertia = list(np.abs(frame_to_body) @ np.asarray(physical_inertia(link.inertia)))
        body.iquat = [1.0, 0.0, 0.0, 0.0]
        body.explicitinertial = True

    # Links 2, 3, 5: DH (x, y, z) -> body (x, -z, y) (the hinge, DH z, is the world y axis).
    arm = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    place(upper, links[2], arm)
    place(fore, links[3], arm)
    # Link 4: its frame sits at the wrist centre, DH z along the forearm (body z).
    link4 = fore.add_body(name="puma_link4", pos=[g.a3, 0.0, g.d4])
    place(link4, links[4], np.eye(3))
    place(wrist, links[5], arm)
    # Link 6 and the gripper: DH z along the tool (body z), symmetric about it.
    for link in (links[6], GRIPPER):
        place(wrist.add_body(name=link.name), link, np.eye(3))
    set_joints(spec, joints)
    return spec


def set_joints(spec: mujoco.MjSpec, joints: JointModel) -> None:
    """Put ``joints``' motor inertia and friction on a planar spec (its bodies' inertias grow by the
    on-link rotors and the extra inertia; an isotropic addition keeps every body physical)."""
    for body_name, joint_name, motor, extra, viscous, coulomb in zip(
        PLANAR_BODIES,
        PLANAR_JOINT_NAMES,
        joints.motor_inertia,
        joints.extra_inertia,
        joints.viscous,
        joints.coulomb,
        strict=True,
    ):
        joint = spec.joint(joint_name)
        on_link = extra + (motor if joints.placement is MotorInertia.LINK else 0.0)
        joint.armature = motor if joints.placement is MotorInertia.ARMATURE else 0.0
        body = spec.body(body_name)
        body.inertia = list(np.asarray(body.inertia) + on_link)
        joint.damping = [viscous, *list(np.atleast_1d(joint.damping)[1:])]
        joint.frictionloss = coulomb
