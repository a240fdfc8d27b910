"""The terminal summary of ``puma-eval``: one line per controller, best first, at most 100 columns.

Per controller, over every scenario and seed it played (the scorecard's records):

| column | meaning |
|--------|---------|
| mean RMS | mean over its scenarios of the RMS position error [mm] (seeds averaged; a path set: its paths) |
| worst RMS | the largest of those, and the scenario it came from |
| worst max | the largest max position error of any episode [mm] (a path set: of any of its paths) |
| saturated | the share of steps with a joint at its torque limit, mean over its scenarios [%] |
| ended early | episodes that terminated before the path's end, out of all it played |

Controllers are ranked by mean RMS, those with an episode that ended early after those without
(an ended episode's RMS covers only the steps it ran). A controller that played only some of the
run's scenarios (the MPC of the default run) is ranked after those that played them all, by its
mean over its own, with a ``*`` by its rank and a line under the table naming its scenarios. A name too long
for its column is cut in the middle, keeping its end (``:ATTR``, ``@MODEL``), and is given whole
under the table. The full table (every scenario, every metric) is in the run folder's
``scorecard.md`` (and ``.json``, ``.csv``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

WIDTH = 100
NAMES_WIDTH = 37  # the controller and scenario columns share what the other columns leave of WIDTH
SCENARIO_WIDTH = 13  # the scenario column's width when the names leave room for it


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
    partial: bool = False  # it played fewer scenarios than another controller: ranked after, marked *


def _episodes(record: Mapping[str, Any]) -> tuple[int, int]:
    """(episodes ended early, episodes) of one record (a path set holds one episode per path)."""
    if "paths" in record:
        return int(record["terminated_paths"]), int(record["paths"])
    return int(bool(record["terminated"])), 1


def summarize_controllers(records: Sequence[Mapping[str, Any]]) -> list[ControllerSummary]:
    """One summary per controller, best first (the module doc's ranking)."""
    by_controller: dict[str, dict[str, list[Mapping[str, Any]]]] = {}
    for r in records:
        by_controller.setdefault(r["controller"], {}).setdefault(r["scenario"], []).append(r)
    out = []
    for controller, scenarios in by_controller.items():
        rms = {name: float(np.mean([r["rms_position_error_mm"] for r in rows])) for name, rows in scenarios.items()}
        rows = [r for group in scenarios.values() for r in group]
        worst_max = max(float(r.get("largest_max_position_error_mm", r["max_position_error_mm"])) for r in rows)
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
    played_all = max((s.scenarios for s in out), default=0)
    out = [replace(s, partial=s.scenarios < played_all) for s in out]
    return sorted(out, key=lambda s: (s.partial, s.ended_early > 0, s.mean_rms_mm))


def _fit(text: str, width: int) -> str:
    """``text`` cut to ``width`` in the middle, with an ellipsis: its end is what tells two long
    names apart (``file.py:TaskPD`` and ``file.py:TaskPD2``, a scenario's plant tag), so it keeps
    the part from its last ``:`` or ``@`` whole where that leaves 4 characters before it."""
    if len(text) <= width:
        return text
    separator = max(text.rfind(":"), text.rfind("@"))
    end = text[separator:] if separator > 0 else ""
    if not end or len(end) > width - 5:
        end = text[-((width - 1) // 2) :] if width > 2 else ""
    return text[: width - 1 - len(end)] + "…" + end


def _fit_name(name: str, width: int) -> str:
    """A controller's name cut to ``width``; a controller on a model file keeps its own name and the
    end of the file's path (``osc_observer@…/model.yaml``)."""
    head, _, model = name.partition("@")
    room = width - len(head) - 2  # what is left for the path after "@" and the ellipsis
    if len(name) <= width or "/" not in model or room < 4:
        return _fit(name, width)
    tail = model[-room:]
    if "/" in tail[1:] and model[-room - 1] != "/":  # from a folder's start, not mid-name
        tail = tail[tail.index("/", 1) :]
    return f"{head}@…{tail}"


def _column_widths(names: Sequence[str], scenarios: Sequence[str]) -> tuple[int, int]:
    """The widths of the controller and scenario columns, which share ``NAMES_WIDTH``: each as wide
    as its longest entry where both fit (the scenario column at least ``SCENARIO_WIDTH`` where the
    names leave room), else the split that cuts the fewest entries (a tie: the wider name column),
    neither column wider than its longest entry."""
    name, scenario = max([len("controller"), *map(len, names)]), max([len("in scenario"), *map(len, scenarios)])
    if name + max(scenario, SCENARIO_WIDTH) <= NAMES_WIDTH:
        return name, max(scenario, SCENARIO_WIDTH)
    if name + scenario <= NAMES_WIDTH:
        return name, NAMES_WIDTH - name

    def cut(width: int) -> int:
        return sum(len(n) > width for n in names) + sum(len(s) > NAMES_WIDTH - width for s in scenarios)

    widths = range(max(len("controller"), NAMES_WIDTH - scenario), min(name, NAMES_WIDTH - len("in scenario")) + 1)
    best = min(widths, key=lambda width: (cut(width), -width))
    return best, NAMES_WIDTH - best


def format_summary(records: Sequence[Mapping[str, Any]], scorecard: str | None = None) -> str:
    """The summary table (and where the full scorecard is), every line at most ``WIDTH`` columns."""
    rows = summarize_controllers(records)
    name_width, scenario_width = _column_widths([r.controller for r in rows], [r.worst_scenario for r in rows])
    head = (
        f"{'#':>2}  {'controller':<{name_width}}  {'mean RMS':>9}  {'worst RMS':>9}  {'in scenario':<{scenario_width}}"
        f"  {'worst max':>9}  {'saturated':>9}  {'ended early':>11}"
    )
    units = f"{'':>2}  {'':<{name_width}}  {'[mm]':>9}  {'[mm]':>9}  {'':<{scenario_width}}  {'[mm]':>9}  {'[%]':>9}"
    lines = [head, units.rstrip()]
    for rank, r in enumerate(rows, 1):
        mark = "*" if r.partial else " "
        lines.append(
            f"{rank:>2}{mark} {_fit_name(r.controller, name_width):<{name_width}}  {r.mean_rms_mm:>9.3f}"
            f"  {r.worst_rms_mm:>9.3f}  {_fit(r.worst_scenario, scenario_width):<{scenario_width}}"
            f"  {r.worst_max_mm:>9.2f}  {100 * r.saturated_fraction:>9.1f}  {f'{r.ended_early}/{r.episodes}':>11}"
        )
    scenarios = sorted({r["scenario"] for r in records})
    seeds = sorted({int(r["seed"]) for r in records})
    lines.append(
        _fit(f"ranked by mean RMS over {len(scenarios)} scenario(s), seed(s) {', '.join(map(str, seeds))}", WIDTH)
    )
    for r in rows:
        if r.scenarios < len(scenarios):  # its mean is over fewer scenarios than the others'
            played = sorted({rec["scenario"] for rec in records if rec["controller"] == r.controller})
            lines.append(_fit(f"  * {r.controller} over {r.scenarios} of them only: {', '.join(played)}", WIDTH))
    cut = [(rank, r.controller) for rank, r in enumerate(rows, 1) if len(r.controller) > name_width]
    if cut:  # whole, to be told apart and copied (a name longer than a line keeps its own line)
        lines += ["names cut above, whole:", *(f"{rank:>2}  {name}" for rank, name in cut)]
    cut_scenarios = list(dict.fromkeys(r.worst_scenario for r in rows if len(r.worst_scenario) > scenario_width))
    if cut_scenarios:  # the same for the scenarios named in the table
        lines += ["scenarios cut above, whole:", *(f"    {name}" for name in cut_scenarios)]
    if scorecard is not None:
        where = f"full scorecard: {scorecard}"
        # A path too long for one line gets a line of its own, whole: it is there to be copied.
        lines += [where] if len(where) <= WIDTH else ["full scorecard:", scorecard]
    return "\n".join(lines) + "\n"
