"""Named evaluation scenarios: each one is a set of ``PumaTrack-v0`` keyword arguments.

The plant changes (payload, friction, torque noise) are the plant's only: every analytic controller
keeps its own nominal model (``puma_env.model.load_model()``), so a scenario that changes the plant
is a real model mismatch for it.

| name | task | plant |
|------|------|-------|
| nominal | C4: three blended circles, 20 s | nominal |
| circle | C1: one circle in 5 s, starting with a velocity jump | nominal |
| payload | C4 | +1 kg point mass at the tool tip |
| friction | C4 | viscous and Coulomb friction 1.5 x nominal |
| torque_noise | C4 | C5b: Gaussian torque noise, std 2 % of each joint's limit, every control step |
| line | C5: the C1 circle's horizontal diameter, back and forth | nominal |
| square | C5: the square inscribed in the C1 circle | nominal |
| word | C5: "PUMA" in a single-stroke (Hershey) font | nominal |
| unseen_paths | every path of the test set ``configs/paths/test.yaml`` (24 sampled paths no training sees) | nominal |
| pumasim | C4 | the course simulator (``plant="pumasim"``): PUMA geometry, its motor inertia and friction |
| pumasim_tracker | C4 | pumasim, the tip measured by a tracker (``sensors="encoders+tracker"``) |

A scenario with a ``path_set`` runs one episode per path of the set (the path as the trajectory,
the other kwargs the scenario's) and scores the set as one row: the mean of every metric over the
paths, and the worst path (``train.evaluation.scorecard.path_set_record``).

``pumasim`` is the real lab's situation: the controllers' model is the seed's chain and lumped links,
the plant the course simulator (``benchmarks/pumasim``), a kinematic and a dynamic mismatch at once.
The robot measures its encoders only, so a policy too sees its tip through the seed's chain. A
scenario's ``robot_models`` add rows to a run of the default controllers: each baseline on each of
those models too (``osc@pumasim``, the course simulator as identified). ``pumasim_tracker`` mounts an
external tracker: the policies observe the true tip and the analytic controllers are handed it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from train.path_sets import TEST_SET, load_path_set

# C5b "added torque errors and noise": 2 % of the limits is 3.1, 1.8 and 0.4 Nm of white noise per
# 10 ms control step, of the order of the friction the plain OSC does not model.
TORQUE_NOISE_SCALE = 0.02
PAYLOAD_KG = 1.0
FRICTION_SCALE = 1.5


@dataclass(frozen=True)
class Scenario:
    """A named env configuration. ``env_kwargs`` is read-only; ``make_kwargs()`` returns a copy."""

    name: str
    description: str
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    path_set: Path | None = None  # a path-set file (``train.path_sets``): one episode per path
    robot_models: tuple[str, ...] = ()  # a default run adds each baseline on each of these models
    # The scenario this one varies (``--payload`` & co. make "nominal [payload 0.5 kg]" of "nominal"):
    # the name a controller's ``only_scenarios`` matches; "" is this scenario's own name.
    base_name: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "env_kwargs", MappingProxyType(dict(self.env_kwargs)))
        object.__setattr__(self, "base_name", self.base_name or self.name)

    def make_kwargs(self) -> dict[str, Any]:
        return dict(self.env_kwargs)

    def path_scenarios(self) -> tuple[Scenario, ...]:
        """One scenario per path of the set (the path as ``trajectory``); empty without a set."""
        if self.path_set is None:
            return ()
        return tuple(
            Scenario(self.name, self.description, {**self.env_kwargs, "trajectory": config}, base_name=self.base_name)
            for config in load_path_set(self.path_set)
        )


SCENARIOS: Mapping[str, Scenario] = MappingProxyType(
    {
        s.name: s
        for s in (
            Scenario("nominal", "C4: three blended circles in 20 s, nominal plant", {"trajectory": "blended_circles"}),
            Scenario(
                "circle",
                "C1: one circle in 5 s; starts with a velocity jump (full speed at t = 0)",
                {"trajectory": "circle"},
            ),
            Scenario(
                "payload",
                f"C4 with +{PAYLOAD_KG:g} kg at the tool tip (not in the controllers' model)",
                {"trajectory": "blended_circles", "payload": PAYLOAD_KG},
            ),
            Scenario(
                "friction",
                f"C4 with plant friction {FRICTION_SCALE:g} x nominal (viscous and Coulomb)",
                {"trajectory": "blended_circles", "friction_scale": FRICTION_SCALE},
            ),
            Scenario(
                "torque_noise",
                f"C5b: C4 with Gaussian torque noise, std {TORQUE_NOISE_SCALE:.0%} of each joint's limit",
                {"trajectory": "blended_circles", "torque_noise_scale": TORQUE_NOISE_SCALE},
            ),
            Scenario(
                "line",
                "C5: the circle's horizontal diameter, (0.8, 0.35) -> (0.4, 0.35) and back",
                {"trajectory": "line"},
            ),
            Scenario("square", "C5: the square inscribed in the C1 circle (a polygon)", {"trajectory": "square"}),
            Scenario("word", "C5: 'PUMA' in a single-stroke (Hershey) font", {"trajectory": "word"}),
            Scenario(
                "unseen_paths",
                "the test set: 24 sampled paths (circles, blended circles, polylines, words) no training sees",
                path_set=TEST_SET,
            ),
            Scenario(
                "pumasim",
                "C4 on the course simulator's plant (PUMA geometry with the a3 offset, its motor inertia and friction)",
                {"trajectory": "blended_circles", "plant": "pumasim"},
                robot_models=("pumasim",),
            ),
            Scenario(
                "pumasim_tracker",
                "pumasim with a tracker: the tip is measured, not computed through the robot's model",
                {"trajectory": "blended_circles", "plant": "pumasim", "sensors": "encoders+tracker"},
                robot_models=("pumasim",),
            ),
        )
    }
)
SCENARIO_NAMES: tuple[str, ...] = tuple(SCENARIOS)

# The default run (`python -m benchmarks --only eval` times it; benchmarks/results-eval.json);
# line and word add little that square does not show.
DEFAULT_SCENARIOS: tuple[str, ...] = (
    "nominal", "circle", "payload", "friction", "torque_noise", "square", "unseen_paths"
)  # fmt: skip


def get_scenario(name: str) -> Scenario:
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; valid: {', '.join(SCENARIO_NAMES)}") from None


def get_scenarios(names: Sequence[str]) -> tuple[Scenario, ...]:
    """The scenarios of ``names`` in order; one error naming every unknown name."""
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        raise ValueError(f"unknown scenario(s) {', '.join(unknown)}; valid: {', '.join(SCENARIO_NAMES)}")
    return tuple(SCENARIOS[n] for n in names)
