"""Where the plant's numbers come from: the simulator's ``puma560.prm`` and how it is lumped.

The planar arm has three links. Each planar link is a rigid group of PUMA links:

=============  ===========================  =====================================================
planar link    PUMA links lumped            why
=============  ===========================  =====================================================
upper arm      2                            turns with PUMA joint 2 (planar q1)
forearm        3 + 4                        joint 4 is frozen, so link 4 is rigid with link 3
wrist + tool   5 + 6 + gripper              links 5, 6 and the gripper turn with joint 5 (q3)
=============  ===========================  =====================================================

Every part's centre of mass is put on its planar link's centre line (the simulator's planar
gravity model does the same: it keeps the offset along the link and drops the few millimetres
across it and out of the plane). Link 4's centre of mass sits at the wrist, 0.4331 m from the
elbow, as in the simulator's lumped forearm. Inertias in the table are about each part's own
centre of mass; they are moved to the composite centre of mass with the parallel-axis theorem.
The MJCF in ``assets/puma_planar.xml`` holds the numbers this module computes; a test checks that
the two agree, so the XML stays the single source of truth of the plant and this module its proof.

Per part: ``axis`` is the inertia about the planar joint axis, ``along`` about the link's centre
line, ``across`` about the third, in-plane-perpendicular axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from puma_env import puma560
from puma_env.puma560 import GRIPPER, LINKS, PUMA560, LinkRow, physical_inertia


@dataclass(frozen=True)
class Part:
    """One row of ``puma560.prm`` (``puma_env.puma560.LINKS``, ``GRIPPER``), expressed along its planar link."""

    name: str
    mass: float  # kg
    com: float  # m from the planar link's joint, along the link
    along: float  # kg m^2, about the link's centre line
    axis: float  # kg m^2, about the planar joint axis
    across: float  # kg m^2, about the in-plane axis perpendicular to the link


def _part(row: LinkRow, along: int, sign: float, axis: int, com: float | None = None) -> Part:
    """``row`` (``puma_env.puma560``'s transcription) along its planar link: its DH axis ``along``
    (0, 1, 2 for x, y, z) points along the link (``sign`` says which way), ``axis`` is the planar
    joint's; the com is the row's along the link unless ``com`` is given."""
    across = 3 - along - axis
    name = row.name.replace("puma_link", "puma link ")
    offset = sign * row.com[along] if com is None else com
    return Part(name, row.mass, offset, row.inertia[along], row.inertia[axis], row.inertia[across])


# PUMA link 2: x along the link, z the joint axis: com 0.068, Ixx along, Iyy across, Izz about the axis.
UPPER_ARM = (_part(LINKS[2], 0, 1.0, 2),)
# PUMA link 3: -y along the forearm (com 0.143), Iyy along, Izz about the axis. PUMA link 4: its z
# is the forearm axis, so Izz is along it; its com is put at the wrist centre (d4 from the elbow).
FOREARM = (_part(LINKS[3], 1, -1.0, 2), _part(LINKS[4], 2, 1.0, 1, com=PUMA560.d4))
# PUMA link 5: at the wrist centre, its z is joint 5 (the planar axis), -y along the tool. Link 6
# and the gripper: z along the tool; the gripper's com is 0.06 + 0.05 = 0.11 m beyond the wrist centre.
WRIST_TOOL = (_part(LINKS[5], 1, -1.0, 2), _part(LINKS[6], 2, 1.0, 1), _part(GRIPPER, 2, 1.0, 1))
LINK_PARTS = (UPPER_ARM, FOREARM, WRIST_TOOL)

# Per planar joint (PUMA joints 2, 3, 5): motor inertia reflected to the joint [kg m^2], viscous
# friction [Nm s/rad], dynamic Coulomb friction [Nm]. The static Coulomb values of the table (5,
# 2.5, 0.2 Nm) are not modelled: MuJoCo's frictionloss has a single level.
MOTOR_INERTIA = puma560.MOTOR_INERTIA
VISCOUS = (10.0, 5.0, 0.5)
COULOMB = (2.5, 1.2, 0.1)
# Seed Table 1, PUMA joints 2, 3, 5 [Nm].
TORQUE_LIMITS = (156.4, 89.4, 20.1)


@dataclass(frozen=True)
class LumpedLink:
    mass: float  # kg
    com: float  # m along the link
    along: float  # kg m^2 about the composite com
    axis: float
    across: float


def lump(parts: tuple[Part, ...]) -> LumpedLink:
    """Combine rigidly joined parts on one centre line (parallel-axis theorem)."""
    mass = sum(p.mass for p in parts)
    com = sum(p.mass * p.com for p in parts) / mass
    shift = [p.mass * (p.com - com) ** 2 for p in parts]
    axis = sum(p.axis for p in parts) + sum(shift)
    across = sum(p.across for p in parts) + sum(shift)
    # Offsets along the line add nothing about it. The table's link 3 breaks the triangle
    # inequality (0.192 + 0.0154 < 0.212), which MuJoCo rejects; only the inertia about the joint
    # axis moves a planar arm, so the smaller of the others (the centre line's) is raised just enough.
    along, across = physical_inertia((sum(p.along for p in parts), across, axis))[:2]
    return LumpedLink(mass=mass, com=com, along=along, axis=axis, across=across)


def lumped_links() -> tuple[LumpedLink, LumpedLink, LumpedLink]:
    upper, fore, wrist = (lump(parts) for parts in LINK_PARTS)
    return upper, fore, wrist


def diaginertia(link_index: int, link: LumpedLink) -> np.ndarray:
    """The MJCF ``diaginertia`` (body x, y, z). The upper arm lies along body x, the others along z;
    the joint axis is body y."""
    if link_index == 0:
        return np.array([link.along, link.axis, link.across])
    return np.array([link.across, link.axis, link.along])
