"""Typed, frozen controller configurations and their YAML loader.

A YAML file (or mapping) holds ``type`` (``osc``, ``osc_observer``, ``jacobian_transpose``,
``spline_pd``, ``computed_torque`` or ``mpc``) and any of that class's fields; missing fields keep
their defaults. Unknown keys and bad values raise ``ValueError`` naming the key and what is valid.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from controllers.nominal import DEFAULT_FRICTION_SMOOTHING
from puma_env.kinematics import ELBOWS, Elbow
from puma_env.validation import check_choice, check_number, check_whole
from puma_env.yaml_files import read_yaml_file

Gains = tuple[float, float, float]

# The seed's tuned task-space gains (Table 3, tuned for its C2 law), per task axis (x, y, alpha).
SEED_KP: Gains = (2500.0, 1500.0, 400.0)
"""The seed's Table 3 stiffness per task axis (x, y, alpha) [1/s^2 for OSC; N/m, N/m, Nm/rad for C2]."""
SEED_KV: Gains = (20.0, 100.0, 40.0)
"""The seed's Table 3 damping per task axis [1/s for OSC; N s/m, N s/m, Nm s/rad for C2]."""


def _is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _gains(value: object, name: str, unit: str, what: str = "gain") -> Gains:
    valid = f"a list of 3 finite numbers >= 0 [{unit}]"
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__"):
        raise ValueError(f"{name} must be {valid}, got {value!r}")
    items = list(value)  # type: ignore[call-overload]
    if len(items) != 3:
        raise ValueError(f"{name} must be {valid}, got {len(items)} values: {value!r}")
    for item in items:
        if not _is_number(item) or not math.isfinite(item):
            raise ValueError(f"{name} must be {valid}, got {value!r}")
        if item < 0:
            raise ValueError(f"{name} must be {valid}; negative {what} {item!r} in {value!r}")
    return (float(items[0]), float(items[1]), float(items[2]))


def _positive(value: object, name: str, unit: str) -> float:
    return check_number(name, value, 0.0, strict=True, unit=unit)


def _flag(value: object, name: str) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be true or false, got {value!r}")
    return value


def _set(obj: object, name: str, value: object) -> None:
    object.__setattr__(obj, name, value)  # normalizing inside a frozen dataclass


@dataclass(frozen=True)
class OSCConfig:
    """Inertia-decoupled operational space control (the law the C3 plots are drawn with here, on the
    seed's Table 3 numbers read as accelerations).

    Attributes:
        kp: stiffness per task axis (x, y, alpha) [1/s^2] (an acceleration per unit error).
        kv: damping per task axis [1/s].
        friction_compensation: add the nominal viscous + smoothed Coulomb friction torque.
        singularity_damping: eigenvalue threshold eps of the task-space inverse inertia J M^-1 J^T
            [1/kg; 1/(kg m^2) on the alpha axis, SI numbers compared as they are]. Eigenvalues >= eps
            are inverted exactly; below, 1 / sigma is replaced by sigma / eps^2 (damping
            lambda^2 = eps^2 - sigma^2), which is continuous at eps and bounds the task inertia by
            1/eps. Along C4 the smallest eigenvalue is 2.5e-3, so the default 1e-4 never damps the
            lab's tasks.
        friction_smoothing: speed eps [rad/s] in coulomb * tanh(dq / eps).
    """

    kp: Gains = SEED_KP
    kv: Gains = SEED_KV
    friction_compensation: bool = False
    singularity_damping: float = 1e-4
    friction_smoothing: float = DEFAULT_FRICTION_SMOOTHING

    def __post_init__(self) -> None:
        _set(self, "kp", _gains(self.kp, "kp", "1/s^2"))
        _set(self, "kv", _gains(self.kv, "kv", "1/s"))
        _flag(self.friction_compensation, "friction_compensation")
        _set(self, "singularity_damping", _positive(self.singularity_damping, "singularity_damping", "1/kg"))
        _set(self, "friction_smoothing", _positive(self.friction_smoothing, "friction_smoothing", "rad/s"))


def check_observer(gain: object, order: object, lookahead: object, prefix: str = "") -> tuple[float, int, float]:
    """The momentum observer's (gain [1/s] > 0, order 1 or 2, lookahead [s] >= 0), checked in this
    order, for its config (``prefix`` "observer_" names the keys) and ``MomentumObserver`` alike."""
    gain = check_number(f"{prefix}gain", gain, 0.0, strict=True, unit="1/s")
    if isinstance(order, bool) or not isinstance(order, numbers.Integral) or order not in (1, 2):
        raise ValueError(f"{prefix}order must be 1 or 2, got {order!r}")
    return gain, int(order), check_number(f"{prefix}lookahead", lookahead, 0.0, unit="s")


# The observer OSC's damping: critical (kv = 2 sqrt(kp)) on x, the seed's on y and alpha. The seed's
# kv_x = 20 (damping ratio 0.2) cannot carry a disturbance observer under an inertia mismatch: the
# observer cancels the mismatch's inertial torque with a lag, which acts as negative damping of up
# to about mismatch x omega_n / 2 (omega_n = 50 rad/s on x), and +1 kg at the tip already makes that
# loop oscillate and grow. ``python -m benchmarks.observer_variants`` shows both.
OBSERVER_KV: Gains = (100.0, 100.0, 40.0)


@dataclass(frozen=True)
class OSCObserverConfig(OSCConfig):
    """OSC (all of ``OSCConfig``; kv defaults to ``OBSERVER_KV`` = (100, 100, 40) 1/s, friction
    compensation on) with a generalized-momentum disturbance observer.

    Attributes:
        observer_gain: the observer's bandwidth K_O [1/s]: the estimate follows a step of the
            unmodelled torque with time constant 1 / K_O (at 100 Hz, 1 - exp(-K_O dt) of the way per
            step).
        observer_order: 1 (the first-order observer) or 2 (the estimate and its rate, a double pole
            at -K_O: no lag behind a disturbance that changes at a steady rate).
        observer_lookahead: time [s] the second-order estimate is extrapolated by its rate, from the
            middle of the last control step (what the momentum balance measures) towards the step
            the torque is held for; ignored at order 1.
    """

    kv: Gains = OBSERVER_KV
    friction_compensation: bool = True
    observer_gain: float = 100.0
    observer_order: Literal[1, 2] = 1
    observer_lookahead: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        checked = check_observer(self.observer_gain, self.observer_order, self.observer_lookahead, "observer_")
        for name, value in zip(("observer_gain", "observer_order", "observer_lookahead"), checked, strict=True):
            _set(self, name, value)


@dataclass(frozen=True)
class JTConfig:
    """The sheet's Jacobian-transpose law (C2): tau = J^T (kp e + kv de) + G(q).

    Defaults: the seed's Table 3 numbers, as the sheet uses them.

    Attributes:
        kp: task stiffness per axis (x, y, alpha) [N/m, N/m, Nm/rad].
        kv: task damping per axis [N s/m, N s/m, Nm s/rad].
    """

    kp: Gains = SEED_KP
    kv: Gains = SEED_KV

    def __post_init__(self) -> None:
        _set(self, "kp", _gains(self.kp, "kp", "N/m, N/m, Nm/rad"))
        _set(self, "kv", _gains(self.kv, "kv", "N s/m, N s/m, Nm s/rad"))


@dataclass(frozen=True)
class SplinePDConfig:
    """Joint-space PD with gravity compensation along a cubic spline (B2).

    The default gains are chosen for the 100 Hz loop with the torque held for 10 ms: the loop
    linearized at the lab's configurations (B1's via points, B2c's ends, C4's path; M_ii = 6.6-8.5,
    1.46, 0.19 kg m^2 with the armature; plant viscous friction included) has discrete poles of
    modulus <= 0.84 and an equivalent damping ratio >= 0.63 (tests/test_spline_pd.py computes
    them); kv dt / M_ii <= 0.45, 0.75, 0.83 stays well below the stability bound 2, and the
    Coulomb dead band coulomb / kp is 0.42, 0.40, 0.20 mrad.

    Attributes:
        kp: stiffness per joint [Nm/rad].
        kv: damping per joint [Nm s/rad].
        knot_spacing: largest time between the inverse-kinematics knots of a task-space path [s];
            with exact knot velocities, 0.1 s interpolates C4 to 2e-5 rad per joint (1.5 um at the
            tip).
        elbow: inverse-kinematics branch for task-space paths ("down" is the lab's).
    """

    kp: Gains = (6000.0, 3000.0, 500.0)
    kv: Gains = (300.0, 110.0, 16.0)
    knot_spacing: float = 0.1
    elbow: Elbow = "down"

    def __post_init__(self) -> None:
        _set(self, "kp", _gains(self.kp, "kp", "Nm/rad"))
        _set(self, "kv", _gains(self.kv, "kv", "Nm s/rad"))
        _set(self, "knot_spacing", _positive(self.knot_spacing, "knot_spacing", "s"))
        check_choice("elbow", self.elbow, ELBOWS)


@dataclass(frozen=True)
class ComputedTorqueConfig:
    """Joint-space computed-torque control along the inverse kinematics of a task path.

    The default gains (natural frequency 40 rad/s, damping ratio 1) keep kv dt = 0.8 at the 100 Hz
    loop with the torque held for 10 ms.

    Attributes:
        kp: stiffness per joint [1/s^2] (a joint acceleration per unit joint error).
        kv: damping per joint [1/s].
        friction_compensation: add the nominal viscous + smoothed Coulomb friction torque.
        friction_smoothing: speed eps [rad/s] in coulomb * tanh(dq / eps).
        elbow: inverse-kinematics branch ("down" is the lab's).
    """

    kp: Gains = (1600.0, 1600.0, 1600.0)
    kv: Gains = (80.0, 80.0, 80.0)
    friction_compensation: bool = True
    friction_smoothing: float = DEFAULT_FRICTION_SMOOTHING
    elbow: Elbow = "down"

    def __post_init__(self) -> None:
        _set(self, "kp", _gains(self.kp, "kp", "1/s^2"))
        _set(self, "kv", _gains(self.kv, "kv", "1/s"))
        _flag(self.friction_compensation, "friction_compensation")
        _set(self, "friction_smoothing", _positive(self.friction_smoothing, "friction_smoothing", "rad/s"))
        check_choice("elbow", self.elbow, ELBOWS)


MAX_HORIZON = 100
"""The MPC's longest horizon [steps]. The plan is a dense QP of 3H variables, its matrices growing as
H^2 (a horizon of 10**12 is a MemoryError at build) and a call's time with H (measured: 7 times from
10 to 100 steps, far below H^3 at these sizes): at H = 100 (1 s of prediction at 10 ms) the median
call, ``python -m benchmarks.mpc_call --horizon 100``, already takes the whole 10 ms control step on
the 2-core machine shared with other jobs (10.0 ms, its CPU 6.2 ms; 1.4 ms at the shipped 10, 2.5 ms
at 50; ``benchmarks/RESULTS.md``), so a longer plan cannot be solved at the env's 100 Hz."""


@dataclass(frozen=True)
class MPCConfig(OSCObserverConfig):
    """Receding-horizon tracking within the torque limits (``controllers.mpc``), with the observer
    OSC's model, friction compensation and momentum observer (all of ``OSCObserverConfig``; its
    kp and kv are the fallback OSC's gains). The cost's weights are per task axis (x, y, alpha),
    relative to the acceleration term. The defaults are the shipped ``mpc.yaml``'s, from
    ``python -m benchmarks.mpc_variants``.

    Attributes:
        horizon: prediction steps H [steps] of ``step`` each, 1 to ``MAX_HORIZON`` (100: there a
            call's p99 reaches the 10 ms control step; ``python -m benchmarks.mpc_call --horizon 100``).
        step: the prediction step [s]: the env's control period (10 ms at the default frame_skip).
        position_weight: on the predicted pose error [1/s^4] (x, y, alpha).
        velocity_weight: on the predicted velocity error [1/s^2].
        acceleration_weight: on the task acceleration's departure from the path's [1].
        torque_rate_weight: on the change of each joint's torque from step to step
            [(m/s^2)^2/Nm^2], the first step's from the last torque commanded.
        torque_margin: the fraction of each torque limit the plan leaves free:
            |tau| <= (1 - margin) limit.
        solver: "proxsuite" (the default) or "osqp" (``controllers.qp``).
        tolerance: the solver's absolute and relative residual tolerance.
        max_iterations: the solver's iteration cap (``controllers.qp.QPSolver``: OSQP's ADMM
            iterations, ProxSuite's inner ones); a solve that needs more falls back.
        warm_start: start each solve from the last plan shifted by one step (else the solver's cold
            start).
    """

    horizon: int = 10
    step: float = 0.01
    position_weight: Gains = (6.0e7, 6.0e7, 6.0e6)
    velocity_weight: Gains = (1.0e3, 1.0e3, 1.0e3)
    acceleration_weight: Gains = (1.0, 1.0, 1.0)
    torque_rate_weight: Gains = (1.0e-3, 1.0e-3, 1.0e-3)
    torque_margin: float = 0.002
    solver: str = "proxsuite"
    tolerance: float = 1e-6
    max_iterations: int = 200
    warm_start: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        _set(self, "horizon", check_whole("horizon", self.horizon))
        if self.horizon > MAX_HORIZON:
            raise ValueError(
                f"horizon must be a whole number <= {MAX_HORIZON} [steps] (MAX_HORIZON: a longer plan is not "
                f"solved within a 10 ms control step), got {self.horizon!r}"
            )
        _set(self, "step", _positive(self.step, "step", "s"))
        for name, unit in (
            ("position_weight", "1/s^4"),
            ("velocity_weight", "1/s^2"),
            ("acceleration_weight", "1"),
            ("torque_rate_weight", "(m/s^2)^2/Nm^2"),
        ):
            _set(self, name, _gains(getattr(self, name), name, unit, what="weight"))
        weights = zip(self.position_weight, self.velocity_weight, self.acceleration_weight, strict=True)
        if any(sum(axis) <= 0 for axis in weights):
            raise ValueError(
                "each task axis needs a position, velocity or acceleration weight > 0 (else the cost does not "
                f"determine its plan), got position_weight={self.position_weight!r}, "
                f"velocity_weight={self.velocity_weight!r}, acceleration_weight={self.acceleration_weight!r}"
            )
        margin = self.torque_margin
        if not _is_number(margin) or not 0.0 <= margin < 0.5:  # type: ignore[operator]
            raise ValueError(f"torque_margin must be a number in [0, 0.5) (a fraction of the limits), got {margin!r}")
        _set(self, "torque_margin", float(margin))
        check_choice("solver", self.solver, ("osqp", "proxsuite"))
        _set(self, "tolerance", _positive(self.tolerance, "tolerance", "1"))
        _set(self, "max_iterations", check_whole("max_iterations", self.max_iterations))
        _flag(self.warm_start, "warm_start")


ControllerConfig = OSCConfig | OSCObserverConfig | JTConfig | SplinePDConfig | ComputedTorqueConfig | MPCConfig
"""Any controller config: what ``load_controller_config`` returns."""
ConfigType = Literal["osc", "osc_observer", "jacobian_transpose", "spline_pd", "computed_torque", "mpc"]
CONFIG_TYPES: dict[ConfigType, type[ControllerConfig]] = {
    "osc": OSCConfig,
    "osc_observer": OSCObserverConfig,
    "jacobian_transpose": JTConfig,
    "spline_pd": SplinePDConfig,
    "computed_torque": ComputedTorqueConfig,
    "mpc": MPCConfig,
}
"""A config file's ``type`` key -> its config class."""


def load_controller_config(path_or_mapping: str | os.PathLike[str] | Mapping[str, object]) -> ControllerConfig:
    """Build a config from a YAML file or a mapping whose ``type`` key selects the class."""
    if isinstance(path_or_mapping, Mapping):
        raw: object = dict(path_or_mapping)
        source = "controller config"
    elif not isinstance(path_or_mapping, (str, os.PathLike)):
        raise ValueError(f"a controller config is a YAML file path or a mapping, got {path_or_mapping!r}")
    else:
        path = Path(path_or_mapping)
        if not path.is_file():
            why = "is a directory, not a file" if path.is_dir() else "does not exist"
            raise ValueError(f"controller config file {str(path)!r} {why}")
        raw = read_yaml_file(path)  # its errors name the file, line and column
        source = str(path)
    if not isinstance(raw, dict):
        raise ValueError(f"{source} must be a mapping with a 'type' key, got {raw!r}")
    kind = raw.get("type")
    if not isinstance(kind, str) or kind not in CONFIG_TYPES:
        raise ValueError(f"{source}: 'type' must be one of {sorted(CONFIG_TYPES)}, got {kind!r}")
    cls = CONFIG_TYPES[kind]
    fields = {f.name for f in dataclasses.fields(cls)}
    for key in raw:
        if key != "type" and key not in fields:
            raise ValueError(
                f"{source}: unknown key {key!r} for type {kind!r}; valid keys: {sorted(fields | {'type'})}"
            )
    values = {key: value for key, value in raw.items() if key != "type"}
    try:
        return cls(**values)
    except ValueError as error:
        raise ValueError(f"{source}: {error}") from None


__all__ = [
    "CONFIG_TYPES",
    "MAX_HORIZON",
    "OBSERVER_KV",
    "SEED_KP",
    "SEED_KV",
    "ComputedTorqueConfig",
    "ConfigType",
    "ControllerConfig",
    "JTConfig",
    "MPCConfig",
    "OSCConfig",
    "OSCObserverConfig",
    "SplinePDConfig",
    "load_controller_config",
]
