"""The terminal summary of ``puma-eval``: one line per controller, best first, at most 100 columns
(or the terminal's width, down to 64 columns: the numbers' columns narrower, their headings on two
lines).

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

import shutil
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

WIDTH = 100
NAMES_WIDTH = 37  # the controller and scenario columns share what the other columns leave of WIDTH
SCENARIO_WIDTH = 13  # the scenario column's width when the names leave room for it
# Narrower than WIDTH, the other columns take 43: the names get width - 43, at least the two headings.
NARROW_OTHERS = 43
NARROW_MIN = NARROW_OTHERS + len("controller") + len("in scenario")


def terminal_width() -> int:
    """``WIDTH``, or a narrower terminal's width (down to ``NARROW_MIN``) when stdout is one: a
    file or a pipe gets ``WIDTH``."""
    if not sys.stdout.isatty():
        return WIDTH
    return max(NARROW_MIN, min(WIDTH, shutil.get_terminal_size((WIDTH, 24)).columns))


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


def _column_widths(names: Sequence[str], scenarios: Sequence[str], room: int = NAMES_WIDTH) -> tuple[int, int]:
    """The widths of the controller and scenario columns, which share ``room``: each as wide as its
    longest entry where both fit (the scenario column at least ``SCENARIO_WIDTH`` where the names
    leave room), else the split that cuts the fewest entries (a tie: the wider name column),
    neither column wider than its longest entry."""
    name, scenario = max([len("controller"), *map(len, names)]), max([len("in scenario"), *map(len, scenarios)])
    if name + max(scenario, SCENARIO_WIDTH) <= room:
        return name, max(scenario, SCENARIO_WIDTH)
    if name + scenario <= room:
        return name, room - name

    def cut(width: int) -> int:
        return sum(len(n) > width for n in names) + sum(len(s) > room - width for s in scenarios)

    widths = range(max(len("controller"), room - scenario), min(name, room - len("in scenario")) + 1)
    best = min(widths, key=lambda width: (cut(width), -width))
    return best, room - best


def _narrow_widths(rows: Sequence[ControllerSummary]) -> tuple[int, int]:
    """The narrow table's widths of the millimetre columns and of the ended-early column: 7 each
    (``NARROW_OTHERS`` counts them so), wider where a number needs it."""
    numbers = [f"{v:.3f}" for r in rows for v in (r.mean_rms_mm, r.worst_rms_mm)] + [
        f"{r.worst_max_mm:.2f}" for r in rows
    ]
    ended = [f"{r.ended_early}/{r.episodes}" for r in rows]
    return max([7, *map(len, numbers)]), max([7, *map(len, ended)])


def _table(rows: Sequence[ControllerSummary], widths: tuple[int, int], numbers: tuple[int, int] | None) -> list[str]:
    """The table's headings and rows; ``numbers`` (the narrow table's, ``_narrow_widths``): its
    millimetre and ended-early columns that wide, one space apart, their headings on two lines;
    None: the wide table."""
    nw, sw = widths
    if numbers is not None:
        w, ew = numbers
        head = [
            f"{'#':>2}  {'controller':<{nw}} {'mean':>{w}} {'worst':>{w}} {'in scenario':<{sw}} {'worst':>{w}}"
            f" {'sat.':>5} {'ended':>{ew}}",
            f"{'':>2}  {'':<{nw}} {'RMS':>{w}} {'RMS':>{w}} {'':<{sw}} {'max':>{w}} {'':>5} {'early':>{ew}}",
            f"{'':>2}  {'':<{nw}} {'[mm]':>{w}} {'[mm]':>{w}} {'':<{sw}} {'[mm]':>{w}} {'[%]':>5}",
        ]
        cells = (
            f"{{rank:>2}}{{mark}} {{name:<{{nw}}}} {{mean:>{w}.3f}} {{worst:>{w}.3f}} {{scen:<{{sw}}}} {{max:>{w}.2f}}"
            f" {{sat:>5.1f}} {{ended:>{ew}}}"
        )
    else:
        head = [
            f"{'#':>2}  {'controller':<{nw}}  {'mean RMS':>9}  {'worst RMS':>9}  {'in scenario':<{sw}}"
            f"  {'worst max':>9}  {'saturated':>9}  {'ended early':>11}",
            f"{'':>2}  {'':<{nw}}  {'[mm]':>9}  {'[mm]':>9}  {'':<{sw}}  {'[mm]':>9}  {'[%]':>9}",
        ]
        cells = (
            "{rank:>2}{mark} {name:<{nw}}  {mean:>9.3f}  {worst:>9.3f}  {scen:<{sw}}  {max:>9.2f}  {sat:>9.1f}"
            "  {ended:>11}"
        )
    lines = [line.rstrip() for line in head]
    for rank, r in enumerate(rows, 1):
        lines.append(
            cells.format(
                rank=rank,
                mark="*" if r.partial else " ",
                name=_fit_name(r.controller, nw),
                nw=nw,
                mean=r.mean_rms_mm,
                worst=r.worst_rms_mm,
                scen=_fit(r.worst_scenario, sw),
                sw=sw,
                max=r.worst_max_mm,
                sat=100 * r.saturated_fraction,
                ended=f"{r.ended_early}/{r.episodes}",
            )
        )
    return lines


def format_summary(records: Sequence[Mapping[str, Any]], scorecard: str | None = None, width: int = WIDTH) -> str:
    """The summary table (and where the full scorecard is), every line at most ``width`` columns
    (``WIDTH``, or narrower down to ``NARROW_MIN``: the narrow table; there, numbers wider than its
    columns widen them at the names' cost, and past what the names can give, the line)."""
    if not NARROW_MIN <= width <= WIDTH:
        raise ValueError(f"width must be a whole number in [{NARROW_MIN}, {WIDTH}], got {width!r}")
    rows = summarize_controllers(records)
    numbers = _narrow_widths(rows) if width < WIDTH else None
    if numbers is None:
        room = NAMES_WIDTH
    else:
        w, ew = numbers
        room = max(width - NARROW_OTHERS - 3 * (w - 7) - (ew - 7), len("controller") + len("in scenario"))
    name_width, scenario_width = _column_widths([r.controller for r in rows], [r.worst_scenario for r in rows], room)
    lines = _table(rows, (name_width, scenario_width), numbers)
    scenarios = sorted({r["scenario"] for r in records})
    seeds = sorted({int(r["seed"]) for r in records})
    lines.append(
        _fit(f"ranked by mean RMS over {len(scenarios)} scenario(s), seed(s) {', '.join(map(str, seeds))}", width)
    )
    for r in rows:
        if r.scenarios < len(scenarios):  # its mean is over fewer scenarios than the others'
            played = sorted({rec["scenario"] for rec in records if rec["controller"] == r.controller})
            lines.append(_fit(f"  * {r.controller} over {r.scenarios} of them only: {', '.join(played)}", width))
    cut = [(rank, r.controller) for rank, r in enumerate(rows, 1) if len(r.controller) > name_width]
    if cut:  # whole, to be told apart and copied (a name longer than a line keeps its own line)
        lines += ["names cut above, whole:", *(f"{rank:>2}  {name}" for rank, name in cut)]
    cut_scenarios = list(dict.fromkeys(r.worst_scenario for r in rows if len(r.worst_scenario) > scenario_width))
    if cut_scenarios:  # the same for the scenarios named in the table
        lines += ["scenarios cut above, whole:", *(f"    {name}" for name in cut_scenarios)]
    if scorecard is not None:
        where = f"full scorecard: {scorecard}"
        # A path too long for one line gets a line of its own, whole: it is there to be copied.
        lines += [where] if len(where) <= width else ["full scorecard:", scorecard]
    return "\n".join(lines) + "\n"
