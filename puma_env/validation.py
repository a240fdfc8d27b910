"""One wording for each kind of refused argument, so that the same mistake reads the same in the
env, the model, the trajectories, the feasibility check, the course simulator and the controllers:

* a number: ``NAME must be a finite number [>= | > BOUND | <= BOUND | in [LOW, HIGH]] [[UNIT]], got VALUE``
  (e.g. ``friction_scale must be a finite number >= 0, got nan``);
* a whole number: ``NAME must be a whole number >= BOUND, got VALUE``;
* a choice: ``NAME must be one of ['a', 'b'], got VALUE``;
* an array: ``NAME must be real numbers, got VALUE``.

The ``*_rule`` functions give the expectation alone, for messages raised as something else than a
``ValueError`` (a command line's usage error) or naming a value in their own way."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from numbers import Integral
from typing import Any

import numpy as np


def number_rule(
    minimum: float | None = None, strict: bool = False, unit: str = "", maximum: float | None = None
) -> str:
    """What a number must be, as the messages say it: ``a finite number > 0 [m]``, ``a finite
    number in [0, 5]``."""
    if maximum is None:
        bound = "" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"
    elif minimum is None:
        bound = f" <= {maximum:g}"
    else:
        bound = f" in {'(' if strict else '['}{minimum:g}, {maximum:g}]"
    return f"a finite number{bound}" + (f" [{unit}]" if unit else "")


def check_number(
    name: str,
    value: Any,
    minimum: float | None = None,
    strict: bool = False,
    unit: str = "",
    maximum: float | None = None,
) -> float:
    """``value`` as a float: a real number (not a bool or a string), finite, ``>= minimum`` (``>``
    when ``strict``) and ``<= maximum``; else a ValueError in the one wording (``number_rule``)."""
    rule = number_rule(minimum, strict, unit, maximum)
    if isinstance(value, (bool, str, bytes)):
        raise ValueError(f"{name} must be {rule}, got {value!r}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {rule}, got {value!r}") from None
    low = minimum is not None and (out < minimum or (strict and out == minimum))
    if not math.isfinite(out) or low or (maximum is not None and out > maximum):
        shown = value if type(value) in (int, float) else out  # as given; a NumPy scalar as its float
        raise ValueError(f"{name} must be {rule}, got {shown!r}")
    return out


def whole_rule(minimum: int) -> str:
    """What a count must be, as the messages say it: ``a whole number >= 1``."""
    return f"a whole number >= {minimum}"


def check_whole(name: str, value: Any, minimum: int = 1) -> int:
    """``value`` as an int: an integer (Python's or NumPy's, not a bool) ``>= minimum``."""
    if isinstance(value, bool) or not isinstance(value, Integral) or value < minimum:
        raise ValueError(f"{name} must be {whole_rule(minimum)}, got {value!r}")
    return int(value)


def check_choice(name: str, value: Any, choices: Sequence[str]) -> str:
    """``value`` when it is one of ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {list(choices)}, got {value!r}")
    return value


def check_real_array(name: str, value: Any) -> np.ndarray:
    """``value`` as a float64 array: booleans, integers or floats (not strings, objects or complex
    numbers, whose imaginary part a cast would drop)."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):  # a ragged nesting
        array = np.asarray(None)
    if array.dtype.kind not in "biuf":
        raise ValueError(f"{name} must be real numbers, got {value!r}")
    return array.astype(np.float64, copy=False)


def check_reset_options(options: Any, valid: Sequence[str]) -> Mapping[str, Any]:
    """``reset``'s ``options``: None (as {}) or a mapping whose keys are all in ``valid``. A key
    silently dropped would do what the caller did not ask (a typo of ``reset_mask`` resets every env)."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be None or a dict, got {options!r}")
    if unknown := sorted(set(options) - set(valid), key=repr):
        known = f"valid: {list(valid)}" if valid else "this env takes none"
        raise ValueError(f"options: unknown key(s) {unknown}; {known}")
    return options


def env_suffix(i: int, single: bool) -> str:
    """`` (env i)`` for an error message of a batch face; nothing for the single env, which has no
    env index."""
    return "" if single else f" (env {i})"


def check_actions(actions: Any, num_envs: int, single: bool = False) -> np.ndarray:
    """The (N, 3) float64 action batch; ValueError naming the first bad env and its value. With
    ``single`` (the single env's face, which has no env index) ``actions`` is its one action, (3,)."""
    name, shape = ("action", (3,)) if single else ("actions", (num_envs, 3))
    a = check_real_array(name, actions)
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {a.shape}")
    a = a.reshape(num_envs, 3)
    if not np.isfinite(a).all():
        i = int(np.argmin(np.isfinite(a).all(axis=1)))
        raise ValueError(f"action must be finite, got {a[i].tolist()}{env_suffix(i, single)}")
    return a
