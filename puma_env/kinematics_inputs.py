"""The arguments of ``puma_env.kinematics``: their types and the checks every function runs on them.

An elbow is "down" or "up" (``kinematics.inverse``'s branches). A joint vector, a pose or a
velocity is an array of shape (3,) or a batch (..., 3) of real, finite numbers; link lengths are
three finite numbers >= 0 [m] (L1, L2, L3), None for the model's (``puma_env.model.default_link_lengths()``).
A bad argument raises a ``ValueError`` naming it and what was expected, never NumPy's own words or
a NaN further on.
"""

from __future__ import annotations

import functools
from typing import Literal, TypeAlias

import numpy as np
from numpy.typing import ArrayLike

from puma_env.model import LinkLengths, default_link_lengths
from puma_env.validation import check_real_array

Elbow = Literal["down", "up"]
ELBOWS: tuple[str, ...] = ("down", "up")  # the two inverse-kinematics branches (``kinematics.inverse``)
Lengths: TypeAlias = LinkLengths | tuple[float, float, float] | ArrayLike
"""Link lengths (L1, L2, L3) [m]: a ``LinkLengths`` (checked once per value), or any three numbers."""


def _check_lengths(lengths: Lengths) -> tuple[float, float, float]:
    values = check_real_array("lengths", lengths)
    if values.shape != (3,) or not np.all(np.isfinite(values)) or np.any(values < 0):
        raise ValueError(f"lengths must be three finite link lengths >= 0 [m] (L1, L2, L3), got {lengths!r}")
    l1, l2, l3 = values.tolist()
    return l1, l2, l3


_check_lengths_once = functools.lru_cache(maxsize=64)(_check_lengths)  # per value of a hashable tuple


def checked_lengths(lengths: Lengths | None) -> tuple[float, float, float]:
    """(L1, L2, L3) [m] as floats, the model's for None; ``ValueError`` for anything but three finite
    numbers >= 0."""
    if lengths is None:
        lengths = default_link_lengths()
    try:
        return _check_lengths_once(lengths)  # the model's LinkLengths: checked on the first call only
    except TypeError:  # unhashable (an array, a list)
        return _check_lengths(lengths)


@functools.lru_cache(maxsize=64)
def _read_only_array(values: tuple[float, float, float]) -> np.ndarray:
    array = np.array(values)
    array.flags.writeable = False  # shared by every call with these lengths
    return array


def length_array(lengths: Lengths | None) -> np.ndarray:
    """``checked_lengths`` as an array (L1, L2, L3) [m], one read-only array per value."""
    return _read_only_array(checked_lengths(lengths))


def as_vec3(value: ArrayLike, name: str) -> np.ndarray:
    """``value`` as a float array of shape (3,) or (..., 3) of finite numbers; ``ValueError`` naming
    ``name`` else."""
    arr = check_real_array(name, value)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (..., 3), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite, got {arr!r}")
    return arr
