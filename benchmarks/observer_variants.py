"""``python -m benchmarks.observer_variants``: the disturbance-observer OSC's design choices, measured.

Each variant is an ``OSCObserverConfig`` (the shipped ``osc_observer.yaml`` with some fields
changed) run by ``puma-eval``'s own episode code on the scenarios (seed 0), beside the plain OSC
with the same gains. Printed per scenario: RMS / max position error [mm] and the torque variation
sum |d tau| [Nm] (the scorecard's metrics). About 5 s per variant and scenario set on 2 cores.
``--variants NAME ...`` picks some (default: all, in the order below); ``--scenarios`` others.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

from controllers import ObserverOSC, OperationalSpaceController, OSCConfig, OSCObserverConfig
from controllers.config import SEED_KV
from train.evaluation.episodes import run_episode
from train.evaluation.scenarios import Scenario, get_scenarios
from train.evaluation.scorecard import compute_metrics
from train.evaluation.specs import ControllerSpec
from train.help_format import command_parser

SHIPPED = OSCObserverConfig()
SEED_GAINS: Mapping[str, Any] = {"kv": SEED_KV, "friction_compensation": False}

# name -> (controller class, fields changed from the shipped observer config)
VARIANTS: Mapping[str, tuple[type, Mapping[str, Any]]] = {
    "osc (seed gains)": (OperationalSpaceController, SEED_GAINS),
    "osc_friction (seed gains)": (OperationalSpaceController, {"kv": SEED_KV}),
    "first try: K 30, seed gains": (ObserverOSC, {**SEED_GAINS, "observer_gain": 30.0}),
    "K 100, seed gains": (ObserverOSC, {**SEED_GAINS, "observer_gain": 100.0}),
    "K 200, seed gains": (ObserverOSC, {**SEED_GAINS, "observer_gain": 200.0}),
    "K 30 + friction model, seed gains": (ObserverOSC, {"kv": SEED_KV, "observer_gain": 30.0}),
    "K 100 + friction model, seed gains": (ObserverOSC, {"kv": SEED_KV}),
    "order 2, K 30, seed gains": (ObserverOSC, {**SEED_GAINS, "observer_gain": 30.0, "observer_order": 2}),
    "osc, kv_x 100": (OperationalSpaceController, {"friction_compensation": False}),
    "osc_friction, kv_x 100": (OperationalSpaceController, {}),
    "K 30, kv_x 100": (ObserverOSC, {"friction_compensation": False, "observer_gain": 30.0}),
    "K 60, kv_x 100": (ObserverOSC, {"friction_compensation": False, "observer_gain": 60.0}),
    "K 30 + friction model, kv_x 100": (ObserverOSC, {"observer_gain": 30.0}),
    "K 60 + friction model, kv_x 100": (ObserverOSC, {"observer_gain": 60.0}),
    "shipped: K 100 + friction model, kv_x 100": (ObserverOSC, {}),
    "K 150 + friction model, kv_x 100": (ObserverOSC, {"observer_gain": 150.0}),
    "order 2, K 30 + friction model, kv_x 100": (ObserverOSC, {"observer_gain": 30.0, "observer_order": 2}),
    "order 2, K 50, lookahead 0.01 s + friction model, kv_x 100": (
        ObserverOSC,
        {"observer_gain": 50.0, "observer_order": 2, "observer_lookahead": 0.01},
    ),
}
DEFAULT_SCENARIOS = ("nominal", "payload", "friction", "torque_noise", "circle")


def controller(cls: type, changes: Mapping[str, Any]) -> Any:
    config = dataclasses.replace(SHIPPED, **changes)
    if cls is OperationalSpaceController:
        fields = {f.name for f in dataclasses.fields(OSCConfig)}
        return cls(OSCConfig(**{k: v for k, v in dataclasses.asdict(config).items() if k in fields}))
    return cls(config)


def parse_variants(
    module: str, doc: str, variants: Sequence[str], scenarios: Sequence[str], argv: list[str] | None
) -> tuple[list[str], tuple[Scenario, ...]]:
    """The ``--variants`` and ``--scenarios`` of a variant sweep ``python -m benchmarks.MODULE``."""
    parser = command_parser(f"python -m benchmarks.{module}", doc)
    parser.add_argument(
        "--variants", nargs="+", choices=list(variants), metavar="NAME", default=list(variants),
        help="the rows to run, by name (default: all of them)",
    )  # fmt: skip
    parser.add_argument(
        "--scenarios", nargs="+", metavar="NAME", default=list(scenarios),
        help=f"puma-eval scenario names (default: {' '.join(scenarios)})",
    )  # fmt: skip
    args = parser.parse_args(argv)
    try:
        return args.variants, get_scenarios(args.scenarios)
    except ValueError as error:  # an unknown scenario: one line, before any episode
        parser.error(str(error))


def main(argv: list[str] | None = None) -> None:
    names, scenarios = parse_variants("observer_variants", __doc__, list(VARIANTS), DEFAULT_SCENARIOS, argv)
    print("| variant | " + " | ".join(f"{s.name}: RMS / max [mm], sum abs dtau [Nm]" for s in scenarios) + " |")
    print("|---|" + "---|" * len(scenarios))
    for name in names:
        cls, changes = VARIANTS[name]
        cells = []
        for scenario in scenarios:
            log = run_episode(ControllerSpec(name), scenario, 0, controller=controller(cls, changes))
            m = compute_metrics(log.position_error, log.orientation_error, log.torque, log.saturated, log.reward)
            rms, peak = m["rms_position_error_mm"], m["max_position_error_mm"]
            cell = f"{rms:.4f} / {peak:.3f}, {m['torque_variation_nm']:.0f}"
            cells.append(cell + (f" ({log.termination_reason})" if log.terminated else ""))
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
