"""``python -m benchmarks.mpc_variants``: the MPC's horizon, solver and weights, measured.

Each variant is an ``MPCConfig`` (the shipped ``configs/controllers/mpc.yaml`` with some fields
changed) run by ``puma-eval``'s own episode code on the scenarios (seed 0). Printed per scenario:
RMS / max position error [mm], the torque variation sum |d tau| [Nm] (the scorecard's metrics) and
the solver fallbacks; per variant the median and 99th percentile of the controller call [ms] over
all of its steps (on a busy machine p99 counts the others' work). ``shipped`` is the YAML as it is.
About 5-15 s per variant on 2 idle cores.
``--variants NAME ...`` picks some (default: all, in the order below); ``--scenarios`` others.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from benchmarks.observer_variants import parse_variants
from controllers import CONFIG_DIR, MPCController, load_controller_config
from train.evaluation.episodes import run_episode
from train.evaluation.scorecard import compute_metrics
from train.evaluation.specs import ControllerSpec

SHIPPED = load_controller_config(CONFIG_DIR / "mpc.yaml")
# The first settings tried: lower position weights, no torque-rate term, 1 % of the limits kept free.
FIRST = {
    "position_weight": (6.0e6, 6.0e6, 6.0e6),
    "velocity_weight": (1.0e3, 1.0e3, 1.0e3),
    "torque_rate_weight": (0.0, 0.0, 0.0),
    "torque_margin": 0.01,
}

# name -> fields changed from the shipped config
VARIANTS: Mapping[str, Mapping[str, Any]] = {
    "first try: osqp, Wp 6e6, no rate term, margin 0.01": {**FIRST, "solver": "osqp"},
    "the same, osqp with 4000 iterations": {**FIRST, "solver": "osqp", "max_iterations": 4000},
    "the same on proxsuite": FIRST,
    "the same, Wp_alpha 1e5": {**FIRST, "position_weight": (6.0e6, 6.0e6, 1.0e5)},
    "Wp 6e7, margin 0.002, no rate term": {"torque_rate_weight": (0.0, 0.0, 0.0)},
    "shipped: Wp 6e7, margin 0.002, rate 1e-3, proxsuite": {},
    "osqp with 4000 iterations": {"solver": "osqp", "max_iterations": 4000},
    "H 5": {"horizon": 5},
    "H 20": {"horizon": 20},
    "Wp 2e8": {"position_weight": (2.0e8, 2.0e8, 2.0e7)},
    "Wv 0": {"velocity_weight": (0.0, 0.0, 0.0)},
    "torque rate 1e-2": {"torque_rate_weight": (1.0e-2, 1.0e-2, 1.0e-2)},
    "no observer (K_O tiny), no friction model": {"observer_gain": 1e-9, "friction_compensation": False},
    "cold start": {"warm_start": False},
}
DEFAULT_SCENARIOS = ("nominal", "circle", "payload", "friction")


class Timed:
    """A controller whose calls are timed [s]."""

    def __init__(self, controller: MPCController) -> None:
        self.controller, self.times = controller, []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.controller, name)

    def __call__(self, t: Any, q: Any, dq: Any) -> Any:
        start = time.perf_counter()
        tau = self.controller(t, q, dq)
        self.times.append(time.perf_counter() - start)
        return tau


def main(argv: list[str] | None = None) -> None:
    names, scenarios = parse_variants("mpc_variants", __doc__, list(VARIANTS), DEFAULT_SCENARIOS, argv)
    heads = [f"{s.name}: RMS / max [mm], sum abs dtau [Nm], fallbacks" for s in scenarios]
    print("| variant | " + " | ".join(heads) + " | call median / p99 [ms] |")
    print("|---|" + "---|" * (len(scenarios) + 1))
    for name in names:
        config = dataclasses.replace(SHIPPED, **VARIANTS[name])
        cells, times = [], []
        for scenario in scenarios:
            timed = Timed(MPCController(config))
            log = run_episode(ControllerSpec("mpc"), scenario, 0, controller=timed)
            m = compute_metrics(log.position_error, log.orientation_error, log.torque, log.saturated, log.reward)
            rms, peak, fallbacks = m["rms_position_error_mm"], m["max_position_error_mm"], timed.fallback_count[0]
            cell = f"{rms:.4f} / {peak:.3f}, {m['torque_variation_nm']:.0f}, {fallbacks}"
            cells.append(cell + (f" ({log.termination_reason})" if log.terminated else ""))
            times += timed.times
        median, p99 = (1e3 * float(np.percentile(times, p)) for p in (50, 99))
        print(f"| {name} | " + " | ".join(cells) + f" | {median:.2f} / {p99:.2f} |", flush=True)


if __name__ == "__main__":
    main()
