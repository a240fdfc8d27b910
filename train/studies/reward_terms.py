"""What each reward term costs per step, for given controllers on C4 and the test set.

    python -m train.studies.reward_terms [--controllers osc sac_torque ...]

Runs each controller (``puma-eval`` names: the baselines and shipped policies) on ``nominal`` (C4)
and on every path of the test set, and prints the mean per step of each term of
``puma_env.rewards`` under the default ``RewardWeights``, evaluated on the logged errors and on
the applied torque as the action (a = tau / limits, so the smoothness term measures how rough the
applied torque is, in every action mode). This is the measurement behind the default weights.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from controllers import CONTROLLER_NAMES
from puma_env.model import load_model, torque_limits
from puma_env.rewards import REWARD_TERMS, RewardWeights, reward_terms
from train.evaluation.episodes import run_episode
from train.evaluation.scenarios import get_scenarios
from train.evaluation.scorecard import EpisodeLog
from train.evaluation.specs import ControllerSpec, discover_policies, load_policy
from train.help_format import command_parser


def mean_terms(log: EpisodeLog, weights: RewardWeights) -> dict[str, float]:
    """Per-step means of the reward terms of one episode, the applied torque as the action."""
    a = log.torque / torque_limits(load_model())
    previous = np.vstack([a[:1], a[:-1]])  # the first step's change is not counted (as Sigma|dtau|)
    terms = reward_terms(weights, log.position_error, log.orientation_error, a, previous)
    return {k: float(np.mean(v)) for k, v in terms.items()}


def main(argv: Sequence[str] | None = None) -> int:
    parser = command_parser("python -m train.studies.reward_terms", __doc__)
    parser.add_argument(
        "--controllers",
        nargs="+",
        metavar="NAME",
        default=["osc", "sac_torque", "sac_residual", "ppo_torque"],
        help="built-in controllers and shipped policies (default: osc sac_torque sac_residual ppo_torque)",
    )
    args = parser.parse_args(argv)
    policies = {s.name: s for s in discover_policies()[0]}
    unknown = [name for name in args.controllers if name not in policies and name not in CONTROLLER_NAMES]
    if unknown:  # before any episode
        valid = ", ".join([*CONTROLLER_NAMES, *policies])
        parser.error(f"unknown controller(s) {', '.join(unknown)}; valid: {valid}")
    specs = [policies.get(name) or ControllerSpec(name) for name in args.controllers]
    weights = RewardWeights()
    print(f"mean per step under {weights}")
    print("| controller | scenario | " + " | ".join(REWARD_TERMS) + " | Σ\\|Δτ\\| per step [Nm] |")
    print("|---|---|" + "---:|" * (len(REWARD_TERMS) + 1))
    models = {s.name: load_policy(s) for s in specs if s.kind == "learned"}
    for scenario in get_scenarios(["nominal", "unseen_paths"]):
        runs = scenario.path_scenarios() or (scenario,)
        for spec in specs:
            logs = [run_episode(spec, run, 0, model=models.get(spec.name)) for run in runs]
            means = [mean_terms(log, weights) for log in logs]
            row = {k: np.mean([m[k] for m in means]) for k in REWARD_TERMS}
            dtau = np.mean([np.sum(np.abs(np.diff(log.torque, axis=0))) / max(log.steps - 1, 1) for log in logs])
            cells = " | ".join(f"{row[k]:.4g}" for k in REWARD_TERMS)
            print(f"| {spec.name} | {scenario.name} | {cells} | {dtau:.3g} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
