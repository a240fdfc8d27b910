"""Each env's plant: which model (``default`` or ``pumasim``), its payload, friction and torque noise.

The single env has one plant; the vector env takes each of ``plant``, ``payload``,
``friction_scale`` and ``torque_noise_scale`` either as one value for every env or as a sequence of
``num_envs`` values, so one batch can hold, say, the nominal plant, a payload and the course
simulator side by side. ``PlantSet`` compiles one model per distinct plant (envs that agree share
it) and groups the envs by geometry, since the tip's kinematics depends on the plant's link lengths
and joint offsets.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import mujoco
import numpy as np

from puma_env.model import (
    LinkLengths,
    Plant,
    PlantName,
    as_plant,
    joint_offsets,
    link_inertia,
    link_lengths,
    load_model,
    nominal_friction,
    set_friction,
    set_inertia_scale,
    set_payload,
    torque_limits,
)
from puma_env.observation import Tracking, track
from puma_env.options import SCALE_MAXIMA, check_scalar
from puma_env.trajectories import check_feasible

T = TypeVar("T")


def idle_stages(model: mujoco.MjModel) -> int:
    """MuJoCo disable flags for pipeline stages that cannot change a number of this model, each
    about 10 % of an ``mj_step`` of the plant (benchmarks/RESULTS.md):

    * contacts, when no geom pair can collide (no explicit pairs, no flexes, and every contype or
      every conaffinity 0, as in the plant): collision detection always finds nothing;
    * constraint islands, when the model is a single kinematic tree: every constraint then acts on
      that one tree, the only possible island is the whole problem, and discovering it is pure cost.
    """
    flags = 0
    if not (model.npair or model.nflex) and (not model.geom_contype.any() or not model.geom_conaffinity.any()):
        flags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    if model.ntree == 1:
        flags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    return int(flags)


def env_model(
    friction_scale: float, payload: float, plant: PlantName, path_points: np.ndarray | None = None
) -> mujoco.MjModel:
    """The plant as the env simulates it (idle pipeline stages off)."""
    model = load_model(friction_scale=friction_scale, payload=payload, path_points=path_points, plant=plant)
    model.opt.disableflags |= idle_stages(model)
    return model


def check_plant_scalar(name: str, value: Any) -> float:
    """A plant's number (``payload``, ``friction_scale``, ``torque_noise_scale``): finite, >= 0 and
    at most its ``SCALE_MAXIMA`` entry when it has one."""
    return check_scalar(name, value, maximum=SCALE_MAXIMA.get(name))


@dataclass(frozen=True)
class EnvPlant:
    """One env's plant (validated): the model, a point mass at the tool tip [kg], a factor on the
    viscous and Coulomb friction, and the std of the torque noise as a fraction of each limit."""

    plant: Plant = Plant.DEFAULT
    payload: float = 0.0
    friction_scale: float = 1.0
    torque_noise_scale: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "plant", as_plant(self.plant))
        for name in ("payload", "friction_scale", "torque_noise_scale"):
            object.__setattr__(self, name, check_plant_scalar(name, getattr(self, name)))

    @property
    def model_key(self) -> tuple[Plant, float, float]:
        """What the compiled model depends on (the torque noise is applied by the env)."""
        return self.plant, self.payload, self.friction_scale


def _per_env(name: str, value: Any, num_envs: int, check: Callable[[str, Any], T]) -> list[T]:
    """``value`` for every env, or the sequence of ``num_envs`` values, each checked by ``check``;
    an error names the env whose value is bad."""
    if isinstance(value, (list, tuple, np.ndarray)):
        values = list(value)
        if len(values) != num_envs:
            raise ValueError(f"{name}: a sequence must have num_envs={num_envs} entries, got {len(values)}")
        out = []
        for i, v in enumerate(values):
            try:
                out.append(check(name, v))
            except ValueError as error:
                raise ValueError(f"{error} (env {i})") from None
        return out
    return [check(name, value)] * num_envs


def env_plants(
    num_envs: int,
    plant: PlantName | Sequence[PlantName],
    payload: float | Sequence[float],
    friction_scale: float | Sequence[float],
    torque_noise_scale: float | Sequence[float],
) -> tuple[EnvPlant, ...]:
    """Each env's ``EnvPlant`` from per-env or shared arguments (see the module doc)."""
    columns = (
        _per_env("plant", plant, num_envs, lambda _, value: as_plant(value)),
        _per_env("payload", payload, num_envs, check_plant_scalar),
        _per_env("friction_scale", friction_scale, num_envs, check_plant_scalar),
        _per_env("torque_noise_scale", torque_noise_scale, num_envs, check_plant_scalar),
    )
    return tuple(EnvPlant(*row) for row in zip(*columns, strict=True))


# The (path, plant) pairs found feasible in this process: equal frozen paths on equal plants need no
# second check (puma-eval builds a batch of the same paths and plants for every controller).
_FEASIBLE: set[tuple[Any, tuple[Plant, float, float]]] = set()
_FEASIBLE_MAX = 4096


def _remembered(key: Any, check: Callable[[], None]) -> None:
    """``check()`` unless ``key`` passed it before in this process (``key`` None: not hashable, always)."""
    try:
        if key in _FEASIBLE:
            return
    except TypeError:  # an unhashable trajectory object: always checked
        key = None
    check()
    if key is not None:
        if len(_FEASIBLE) >= _FEASIBLE_MAX:
            _FEASIBLE.clear()
        _FEASIBLE.add(key)


def check_feasible_on(trajectory: Any, plant: EnvPlant, model: mujoco.MjModel) -> None:
    """``check_feasible(trajectory, model).raise_if_infeasible()`` for ``model``, the compiled
    ``plant``; remembered for hashable (frozen) trajectories."""
    _remembered((trajectory, plant.model_key), lambda: check_feasible(trajectory, model).raise_if_infeasible())


RANGE_DRAWS = {
    "payload_range": "payload",
    "friction_scale_range": "friction_scale",
    "inertia_scale_range": "inertia_scale",
}


def check_feasible_at_ranges(trajectory: Any, plants: PlantSet, i: int, options: Any) -> None:
    """``check_feasible_on`` for env ``i``'s plant drawn at each end of each range ``options`` sets
    (the others at the plant's own values), as the single value ``payload=`` is checked: an end no
    path can be followed on (payload_range=(1e30, 1e30)) is refused when the env is made."""
    for name, drawn in RANGE_DRAWS.items():
        bounds = getattr(options, name)
        for value in dict.fromkeys(bounds or ()):  # each end once
            key = (trajectory, plants.plants[i].model_key, drawn, value)

            def check(drawn: str = drawn, value: float = value) -> None:  # the model drawn only when checked
                check_feasible(trajectory, plants.drawn_model(i, **{drawn: value})).raise_if_infeasible()

            try:
                _remembered(key, check)
            except ValueError as error:
                raise ValueError(f"{name}={bounds!r}: with {drawn} {value:g}: {error}") from None


@dataclass(frozen=True)
class Geometry:
    """The tip's kinematics of a group of envs: ``kinematics.forward(q + offsets, lengths)``."""

    lengths: LinkLengths
    offsets: np.ndarray  # (3,) rad
    env_ids: np.ndarray  # the envs of this geometry


class PlantSet:
    """The compiled models of a batch and what the core reads from them.

    Args:
        plants: one ``EnvPlant`` per env.
        randomized: True when each episode draws its own payload, friction or inertia: every env then
            gets a model of its own (a copy), else envs with equal plants share one model object.
        path_points: drawn in every model (the single env's rendered path).
    """

    def __init__(
        self, plants: Sequence[EnvPlant], randomized: bool = False, path_points: np.ndarray | None = None
    ) -> None:
        self.plants = tuple(plants)
        compiled: dict[tuple[Plant, float, float], mujoco.MjModel] = {}
        for p in self.plants:
            if p.model_key not in compiled:
                compiled[p.model_key] = env_model(p.friction_scale, p.payload, p.plant, path_points)
        shared = [compiled[p.model_key] for p in self.plants]
        self.shared_models = shared  # before the per-env copies: what a task is checked on
        self.models: list[mujoco.MjModel] = [copy.copy(m) for m in shared] if randomized else shared
        limits = {tuple(torque_limits(m)) for m in compiled.values()}
        if len(limits) != 1:
            raise ValueError(f"the envs of one batch must share their torque limits, got {sorted(limits)} [Nm]")
        self.torque_limits = torque_limits(self.models[0])
        nominal = {plant: nominal_friction(load_model(plant=plant)) for plant in {p.plant for p in self.plants}}
        self.nominal_friction = [nominal[p.plant] for p in self.plants]  # what friction_scale_range scales
        self.nominal_inertia = [link_inertia(m) for m in shared]  # what inertia_scale_range scales
        self.payload = np.array([p.payload for p in self.plants])
        self.friction_scale = np.array([p.friction_scale for p in self.plants])
        self.torque_noise_scale = np.array([p.torque_noise_scale for p in self.plants])
        by_geometry: dict[tuple[float, ...], list[int]] = {}
        for i, model in enumerate(self.models):
            key = (*link_lengths(model), *joint_offsets(model))
            by_geometry.setdefault(key, []).append(i)
        self.geometries = tuple(
            Geometry(link_lengths(self.models[ids[0]]), joint_offsets(self.models[ids[0]]), np.array(ids))
            for ids in by_geometry.values()
        )
        self.geometry_of = np.zeros(len(self.plants), dtype=np.intp)  # env i's geometry
        for k, geometry in enumerate(self.geometries):
            self.geometry_of[geometry.env_ids] = k

    def randomize(
        self,
        i: int,
        rng: np.random.Generator,
        payload_range: tuple[float, float] | None,
        friction_scale_range: tuple[float, float] | None,
        inertia_scale_range: tuple[float, float] | None,
    ) -> dict[str, float]:
        """Draw env ``i``'s plant of a new episode into its model, in place: the payload, the
        friction's scale and the links' inertia scale, each from its range when one is set. The draws
        come in that order from ``rng``, so a range left unset changes none of the others' values.
        Returns the drawn values by name (``payload``, ``friction_scale``, ``inertia_scale``)."""
        drawn = {}
        ranges = (payload_range, friction_scale_range, inertia_scale_range)
        for name, bounds in zip(RANGE_DRAWS.values(), ranges, strict=True):
            if bounds is not None:
                drawn[name] = float(rng.uniform(*bounds))
        self._draw_into(self.models[i], i, **drawn)
        return drawn

    def _draw_into(
        self,
        model: mujoco.MjModel,
        i: int,
        payload: float | None = None,
        friction_scale: float | None = None,
        inertia_scale: float | None = None,
    ) -> None:
        """Env ``i``'s plant with the values given (None: left as they are) into ``model``, in place."""
        if payload is not None:
            set_payload(model, payload)
        if friction_scale is not None:
            viscous, coulomb = self.nominal_friction[i]
            set_friction(model, viscous * friction_scale, coulomb * friction_scale)
        if inertia_scale is not None:
            set_inertia_scale(model, self.nominal_inertia[i], inertia_scale)

    def drawn_model(self, i: int, **values: float) -> mujoco.MjModel:
        """A copy of env ``i``'s plant before randomization with the draws ``values`` (``payload``,
        ``friction_scale``, ``inertia_scale``)."""
        model = copy.copy(self.shared_models[i])
        self._draw_into(model, i, **values)
        return model

    @property
    def model(self) -> mujoco.MjModel:
        """The first env's model (the one of every env when the batch has one plant)."""
        return self.models[0]

    def track(self, ids: np.ndarray | slice, q: np.ndarray, dq: np.ndarray, desired: np.ndarray) -> Tracking:
        """``observation.track`` of envs ``ids`` (rows of q, dq, desired), each on its own geometry.
        A row gets the same digits in any group: the kinematics works row by row."""
        if len(self.geometries) == 1:
            geometry = self.geometries[0]
            return track(q + geometry.offsets, dq, desired, geometry.lengths)
        group = self.geometry_of[ids]
        parts = []
        for k, geometry in enumerate(self.geometries):
            rows = np.flatnonzero(group == k)
            if rows.size:
                parts.append((rows, track(q[rows] + geometry.offsets, dq[rows], desired[rows], geometry.lengths)))
        fields = []
        for f, first in enumerate(parts[0][1]):
            out = np.empty((len(group), *first.shape[1:]))
            for rows, part in parts:
                out[rows] = part[f]
            fields.append(out)
        return Tracking(*fields)
