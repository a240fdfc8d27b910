"""Task-frame kinematics of ``puma_env.kinematics`` for one state, on Python floats.

The controllers evaluate x, J and J-dot dq every control step. ``puma_env.kinematics`` is the
reference (batched, validated numpy, 30-50 us a call); this is the same algebra for one state in
about 1.5 us, which the per-call budget needs. A test checks the two against each other.

Task frame: x = L1 c1 + L2 s12 + L3 s123, y = -L1 s1 + L2 c12 + L3 c123, alpha = q1 + q2 + q3,
so the alpha row of J is (1, 1, 1) and J-dot dq has no alpha part.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


class TaskTerms(NamedTuple):
    """Pose, the two position rows of J and J-dot dq (floats)."""

    x: float  # m
    y: float  # m
    alpha: float  # rad
    jx: tuple[float, float, float]  # dx/dq [m/rad]
    jy: tuple[float, float, float]  # dy/dq [m/rad]
    jdot_dq_x: float  # m/s^2
    jdot_dq_y: float  # m/s^2


def task_terms(
    q: tuple[float, float, float] | list[float],
    dq: tuple[float, float, float] | list[float],
    lengths: tuple[float, float, float],
) -> TaskTerms:
    """x, J and J-dot dq at (q [rad], dq [rad/s]) for link lengths (L1, L2, L3) [m]."""
    q1, q2, q3 = q
    w1, w2, w3 = dq
    l1, l2, l3 = lengths
    q12 = q1 + q2
    q123 = q12 + q3
    w12 = w1 + w2
    w123 = w12 + w3
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q12), math.cos(q12)
    s123, c123 = math.sin(q123), math.cos(q123)
    # Per-link contributions: the tip's x and y summed outward from the wrist.
    x3, y3 = l3 * s123, l3 * c123
    x2, y2 = l2 * s12 + x3, l2 * c12 + y3
    x1, y1 = l1 * c1 + x2, -l1 * s1 + y2
    jx = (y1, y2, y3)
    jy = (-l1 * c1 - x2, -x2, -x3)
    # d^2/dt^2 of x, y at zero joint acceleration (the velocity-product terms).
    hx = -l1 * c1 * w1 * w1 - l2 * s12 * w12 * w12 - x3 * w123 * w123
    hy = l1 * s1 * w1 * w1 - l2 * c12 * w12 * w12 - y3 * w123 * w123
    return TaskTerms(x1, y1, q123, jx, jy, hx, hy)


def jacobian_matrix(terms: TaskTerms) -> np.ndarray:
    """The 3x3 task Jacobian of ``terms`` as an array."""
    return np.array([terms.jx, terms.jy, (1.0, 1.0, 1.0)])
