"""How large each observation entry gets along the lab's tasks: the measurement behind the scales.

    python -m train.studies.observation_scales [--scenarios nominal circle line square word unseen_paths]

Runs OSC (the tracking a good policy does) and uniformly random actions (an untrained policy, until
it leaves the path) on each scenario and prints, per group of entries of the observation table
(``puma_env.observation``), the scale and the peak |entry| of the scaled observation: "of order
one" means peaks between about 0.1 and 10. The pose and velocity errors are small under OSC by
design (a good tracker); their scale makes 2 cm of error an entry of 1, clipped at 5.
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np

import puma_env
from controllers import make_controller, torques_to_action
from puma_env.observation import OBS_SCALE
from train.evaluation.scenarios import Scenario, get_scenarios
from train.help_format import command_parser

# (first index, end index, what) of the observation table
GROUPS: tuple[tuple[int, int, str], ...] = (
    (0, 3, "sin q"),
    (3, 6, "cos q"),
    (6, 9, "joint velocity dq"),
    (9, 11, "tip position x, y"),
    (11, 12, "tip angle alpha"),
    (12, 15, "tip velocity"),
    (15, 17, "desired position"),
    (17, 18, "desired angle"),
    (18, 21, "desired velocity"),
    (21, 24, "desired acceleration"),
    (24, 27, "pose error"),
    (27, 30, "velocity error"),
    (30, 31, "time left"),
)
POLICIES: tuple[str, ...] = ("osc", "random")


def episode_observations(scenario: Scenario, policy: str, seed: int = 0) -> np.ndarray:
    """The (steps + 1, 31) observations of one episode (reset included) of ``policy`` ('osc' or
    'random') on ``scenario``, or of every path of its path set, stacked."""
    rows = []
    for one in scenario.path_scenarios() or (scenario,):
        env = gym.make(puma_env.ENV_ID, **one.make_kwargs())
        rng = np.random.default_rng(seed)
        obs, info = env.reset(seed=seed)
        ctrl = make_controller("osc") if policy == "osc" else None
        if ctrl is not None:
            ctrl.reset(env.unwrapped.trajectory)
        rows.append(obs)
        done = False
        while not done:
            if ctrl is None:
                action = rng.uniform(-1.0, 1.0, 3)
            else:
                action = torques_to_action(ctrl(info["time"], info["q"], info["dq"]), env.unwrapped.torque_limits)
            obs, _, terminated, truncated, info = env.step(action)
            rows.append(obs)
            done = terminated or truncated
        env.close()
    return np.array(rows)


def peaks(scenarios: Sequence[Scenario], policy: str) -> np.ndarray:
    """Per entry, the largest |scaled observation| over every episode of ``policy``."""
    return np.max([np.abs(episode_observations(s, policy)).max(axis=0) for s in scenarios], axis=0)


def table(scenarios: Sequence[Scenario]) -> str:
    measured = {p: peaks(scenarios, p) for p in POLICIES}
    lines = ["| entries | what | scale | peak, OSC | peak, random actions |", "|---|---|---|---:|---:|"]
    for lo, hi, what in GROUPS:
        scale = ", ".join(f"{s:g}" for s in dict.fromkeys(OBS_SCALE[lo:hi]))
        cells = " | ".join(f"{measured[p][lo:hi].max():.3g}" for p in POLICIES)
        lines.append(f"| {lo}-{hi - 1} | {what} | {scale} | {cells} |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.studies.observation_scales", __doc__)
    parser.add_argument(
        "--scenarios",
        nargs="+",
        metavar="NAME",
        default=["nominal", "circle", "line", "square", "word", "unseen_paths"],
        help="puma-eval scenario names (default: the lab's tasks and the test set)",
    )
    args = parser.parse_args(argv)
    try:
        scenarios = get_scenarios(args.scenarios)
    except ValueError as error:
        parser.error(str(error))
    names = ", ".join(s.name for s in scenarios)
    print(f"peak |scaled observation| over {names}, seed 0\n")
    print(table(scenarios))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
