"""The terminal summary of ``puma-eval``: one line per controller, best first, at most 100 columns.

Per controller, over every scenario and seed it played (the scorecard's records):

| column | meaning |
|--------|---------|
| mean RMS | mean over its scenarios of the RMS position error [mm] (seeds averaged; a path set: its paths) |
| worst RMS | the largest of those, and the scenario it came from |
| worst max | the largest max position error of any episode [mm] (a path set: its worst path's) |
| saturated | the share of steps with a joint at its torque limit, mean over its scenarios [%] |
| ended early | episodes that terminated before the path's end, out of all it played |

Controllers are ranked by mean RMS; a controller that played only some of the run's scenarios
(the MPC of the default run) is ranked by its mean over those, and a line under the table names
them. The full table (every scenario, every metric) is in the run
folder's ``scorecard.md`` (and ``.json``, ``.csv``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

WIDTH = 100
NAME_WIDTH = 24  # a longer name is cut (with an ellipsis); the scorecard has it whole
SCENARIO_WIDTH = 13


@dataclass(frozen=True)
class ControllerSummary:
    """One controller's line (see the module doc)."""

    controller: str
    scenarios: int
    mean_rms_mm: float
    worst_rms_mm: float
    worst_scenario: str
    worst_max_mm: float
    saturated_fraction: float
    ended_early: int
    episodes: int


def _episodes(record: Mapping[str, Any]) -> tuple[int, int]:
    """(episodes ended early, episodes) of one record (a path set holds one episode per path)."""
    if "paths" in record:
        return int(record["terminated_paths"]), int(record["paths"])
    return int(bool(record["terminated"])), 1


def summarize_controllers(records: Sequence[Mapping[str, Any]]) -> list[ControllerSummary]:
    """One summary per controller, ranked by mean RMS (best first)."""
    by_controller: dict[str, dict[str, list[Mapping[str, Any]]]] = {}
    for r in records:
        by_controller.setdefault(r["controller"], {}).setdefault(r["scenario"], []).append(r)
    out = []
    for controller, scenarios in by_controller.items():
        rms = {name: float(np.mean([r["rms_position_error_mm"] for r in rows])) for name, rows in scenarios.items()}
        rows = [r for group in scenarios.values() for r in group]
        worst_max = max(float(r.get("worst_max_position_error_mm", r["max_position_error_mm"])) for r in rows)
        saturated = float(np.mean([np.mean([r["saturated_fraction"] for r in g]) for g in scenarios.values()]))
        ended, episodes = (sum(x) for x in zip(*(_episodes(r) for r in rows), strict=True))
        worst = max(rms, key=lambda name: rms[name])
        out.append(
            ControllerSummary(
                controller=controller,
                scenarios=len(scenarios),
                mean_rms_mm=float(np.mean(list(rms.values()))),
                worst_rms_mm=rms[worst],
                worst_scenario=worst,
                worst_max_mm=worst_max,
                saturated_fraction=saturated,
                ended_early=ended,
                episodes=episodes,
            )
        )
    return sorted(out, key=lambda s: s.mean_rms_mm)


def _fit(text: str, width: int) -> str:
    return text if len(text) <= width else text[: width - 1] + "…"


def format_summary(records: Sequence[Mapping[str, Any]], scorecard: str | None = None) -> str:
    """The summary table (and where the full scorecard is), every line at most ``WIDTH`` columns."""
    rows = summarize_controllers(records)
    name_width = min(max([len("controller"), *(len(r.controller) for r in rows)]), NAME_WIDTH)
    head = (
        f"{'#':>2}  {'controller':<{name_width}}  {'mean RMS':>9}  {'worst RMS':>9}  {'in scenario':<{SCENARIO_WIDTH}}"
        f"  {'worst max':>9}  {'saturated':>9}  {'ended early':>11}"
    )
    units = f"{'':>2}  {'':<{name_width}}  {'[mm]':>9}  {'[mm]':>9}  {'':<{SCENARIO_WIDTH}}  {'[mm]':>9}  {'[%]':>9}"
    lines = [head, units.rstrip()]
    for rank, r in enumerate(rows, 1):
        lines.append(
            f"{rank:>2}  {_fit(r.controller, name_width):<{name_width}}  {r.mean_rms_mm:>9.3f}  {r.worst_rms_mm:>9.3f}"
            f"  {_fit(r.worst_scenario, SCENARIO_WIDTH):<{SCENARIO_WIDTH}}  {r.worst_max_mm:>9.2f}"
            f"  {100 * r.saturated_fraction:>9.1f}  {f'{r.ended_early}/{r.episodes}':>11}"
        )
    scenarios = sorted({r["scenario"] for r in records})
    seeds = sorted({int(r["seed"]) for r in records})
    lines.append(
        _fit(f"ranked by mean RMS over {len(scenarios)} scenario(s), seed(s) {', '.join(map(str, seeds))}", WIDTH)
    )
    for r in rows:
        if r.scenarios < len(scenarios):  # its mean is over fewer scenarios than the others'
            played = sorted({rec["scenario"] for rec in records if rec["controller"] == r.controller})
            lines.append(_fit(f"  {r.controller} over {r.scenarios} of them only: {', '.join(played)}", WIDTH))
    if scorecard is not None:
        where = f"full scorecard: {scorecard}"
        # A path too long for one line gets a line of its own, whole: it is there to be copied.
        lines += [where] if len(where) <= WIDTH else ["full scorecard:", scorecard]
    return "\n".join(lines) + "\n"
