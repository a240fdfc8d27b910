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


@dataclass(frozen=True)
class Part:
    """One row of ``puma560.prm``, expressed along its planar link."""

    name: str
    mass: float  # kg
    com: float  # m from the planar link's joint, along the link
    along: float  # kg m^2, about the link's centre line
    axis: float  # kg m^2, about the planar joint axis
    across: float  # kg m^2, about the in-plane axis perpendicular to the link


# PUMA link 2: com (0.068, 0.006, -0.016) in its frame (x along the link, z the joint axis);
# Ixx = 0.130 (along), Iyy = 0.524 (across), Izz = 0.539 (axis).
UPPER_ARM = (Part("puma link 2", 17.40, 0.068, 0.130, 0.539, 0.524),)
# PUMA link 3: com (0, -0.143, 0.014) (-y along the forearm); Iyy = 0.0154 (along), Izz = 0.212 (axis).
# PUMA link 4: its z is the forearm axis, so Izz = 0.0013 is along it.
FOREARM = (
    Part("puma link 3", 6.04, 0.143, 0.0154, 0.212, 0.192),
    Part("puma link 4", 0.82, 0.4331, 0.0013, 0.0018, 0.0018),
)
# PUMA link 5: at the wrist centre, its z is joint 5 (the planar axis). Link 6 and the gripper:
# z along the tool. The gripper's com is 0.06 + 0.05 = 0.11 m beyond the wrist centre.
WRIST_TOOL = (
    Part("puma link 5", 0.34, 0.0, 0.0003, 0.0004, 0.0003),
    Part("puma link 6", 0.09, 0.032, 0.00004, 0.00015, 0.00015),
    Part("gripper", 0.20, 0.11, 0.02, 0.01, 0.01),
)
LINK_PARTS = (UPPER_ARM, FOREARM, WRIST_TOOL)

# Per planar joint (PUMA joints 2, 3, 5): motor inertia reflected to the joint [kg m^2],
# viscous friction [Nm s/rad], dynamic Coulomb friction [Nm]. The static Coulomb values of the
# table (5, 2.5, 0.2 Nm) are not modelled: MuJoCo's frictionloss has a single level.
MOTOR_INERTIA = (4.710, 0.830, 0.179)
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
    # axis moves a planar arm, so the centre-line inertia is raised just enough to be physical.
    along = max(sum(p.along for p in parts), axis - across)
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
