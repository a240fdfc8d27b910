"""Episode logs, the scorecard's metrics, and its JSON / CSV / Markdown writers (all atomic).

Metrics of one episode (``compute_metrics``), over the n env steps the episode actually ran. Every
per-step value is the one the env reports in ``info`` *after* that step; the reset state is not
counted (it is where the trajectory starts, by construction almost error-free, and no torque has
been applied yet):

| key | definition |
|-----|------------|
| rms_position_error_mm | sqrt(mean_k e_k^2) with e_k = ``info["position_error"]`` (x-y distance), in mm |
| max_position_error_mm | max_k e_k, in mm |
| rms_orientation_error_mrad | sqrt(mean_k a_k^2) with a_k = ``info["orientation_error"]`` (wrapped abs.), mrad |
| saturated_fraction | fraction of steps in which any joint's commanded torque reached its limit |
| rms_torque_nm | sqrt(mean over steps and joints of tau_kj^2), tau = ``info["torque"]`` (applied), Nm |
| rms_torque_j1_nm .. j3_nm | the same per joint |
| torque_variation_nm | sum_{k=1}^{n-1} sum_j abs(tau_kj - tau_(k-1)j), Nm: the applied torque's total variation |
| return | sum_k r_k of the env's rewards |
| terminated | True if the env terminated the episode early (``termination_reason`` says why) |
| steps | n |
| duration_s | the time of the episode's last step, t_n, s |
| wall_s | wall-clock time of the batch that played the episode (reset + steps, controller included) over its envs, s |
| solver_fallbacks | steps whose torque was a solver's fallback (``MPCController``; only its records) |

``torque_variation_nm`` adds up the absolute changes of each joint's applied torque from one step to the
next; the jump from zero to the first torque is not counted.

A path set (the ``unseen_paths`` scenario) is one record per controller and seed
(``path_set_record``): the mean over its paths of every metric above (``steps``: the mean episode
length), ``terminated`` when any path's episode was, ``terminated_paths`` their count, ``paths`` the
number of paths, ``worst_path`` the index of the path with the largest RMS position error,
``worst_`` + each error metric that path's value, and ``largest_max_position_error_mm`` the
largest max position error of any of its paths (``largest_max_path`` that path's index).
"""

from __future__ import annotations

import csv
import errno
import io
import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from puma_env.files import atomic_write_text

REQUIRED_KEYS: tuple[str, ...] = (
    "controller",
    "scenario",
    "seed",
    "rms_position_error_mm",
    "max_position_error_mm",
    "rms_orientation_error_mrad",
    "saturated_fraction",
    "rms_torque_nm",
    "torque_variation_nm",
    "return",
    "terminated",
    "steps",
    "wall_s",
)


@dataclass(frozen=True, eq=False)
class EpisodeLog:
    """Per-step arrays of one episode (n steps; row k is the info after step k+1)."""

    controller: str
    scenario: str
    seed: int
    t: np.ndarray  # (n,) s
    q: np.ndarray  # (n, 3) rad
    dq: np.ndarray  # (n, 3) rad/s
    x: np.ndarray  # (n, 3) task pose (x, y, alpha) [m, m, rad]
    x_desired: np.ndarray  # (n, 3)
    torque: np.ndarray  # (n, 3) Nm applied
    saturated: np.ndarray  # (n, 3) bool
    position_error: np.ndarray  # (n,) m
    orientation_error: np.ndarray  # (n,) rad
    reward: np.ndarray  # (n,)
    terminated: bool
    termination_reason: str | None
    wall_s: float
    fallbacks: int | None = None  # steps commanded by a solver's fallback; None: no solver

    @property
    def steps(self) -> int:
        return int(self.t.shape[0])


def compute_metrics(
    position_error: np.ndarray,
    orientation_error: np.ndarray,
    torque: np.ndarray,
    saturated: np.ndarray,
    reward: np.ndarray,
) -> dict[str, float]:
    """The numeric metrics of the module docstring from per-step arrays (n >= 1 steps)."""
    e = np.asarray(position_error, dtype=float)
    a = np.asarray(orientation_error, dtype=float)
    tau = np.asarray(torque, dtype=float)
    sat = np.asarray(saturated, dtype=bool)
    r = np.asarray(reward, dtype=float)
    n = e.shape[0]
    if n < 1:
        raise ValueError("an episode needs at least one step to be scored, got 0")
    if a.shape != (n,) or r.shape != (n,) or tau.shape != (n, 3) or sat.shape != (n, 3):
        raise ValueError(
            f"per-step arrays must have n = {n} rows (torque and saturated (n, 3)), got orientation "
            f"{a.shape}, torque {tau.shape}, saturated {sat.shape}, reward {r.shape}"
        )
    out = {
        "rms_position_error_mm": 1e3 * math.sqrt(float(np.mean(e**2))),
        "max_position_error_mm": 1e3 * float(np.max(e)),
        "rms_orientation_error_mrad": 1e3 * math.sqrt(float(np.mean(a**2))),
        "saturated_fraction": float(np.mean(np.any(sat, axis=1))),
        "rms_torque_nm": math.sqrt(float(np.mean(tau**2))),
    }
    for j in range(3):
        out[f"rms_torque_j{j + 1}_nm"] = math.sqrt(float(np.mean(tau[:, j] ** 2)))
    out["torque_variation_nm"] = float(np.sum(np.abs(np.diff(tau, axis=0))))
    out["return"] = float(np.sum(r))
    return out


def episode_record(log: EpisodeLog) -> dict[str, Any]:
    """One scorecard record: identification, metrics, episode end and timing (JSON-ready)."""
    record: dict[str, Any] = {"controller": log.controller, "scenario": log.scenario, "seed": int(log.seed)}
    record.update(compute_metrics(log.position_error, log.orientation_error, log.torque, log.saturated, log.reward))
    record.update(
        terminated=bool(log.terminated),
        termination_reason=log.termination_reason,
        steps=log.steps,
        duration_s=float(log.t[-1]),
        wall_s=float(log.wall_s),
    )
    if log.fallbacks is not None:
        record["solver_fallbacks"] = int(log.fallbacks)
    return record


_WORST_KEYS = ("rms_position_error_mm", "max_position_error_mm", "rms_orientation_error_mrad", "torque_variation_nm")


def path_set_record(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One record of a path set from the per-path records of one controller and seed."""
    if not records:
        raise ValueError("a path set needs at least one path record, got none")
    first = records[0]
    out: dict[str, Any] = {"controller": first["controller"], "scenario": first["scenario"], "seed": first["seed"]}
    for key, value in first.items():
        if key not in out and isinstance(value, (int, float)) and not isinstance(value, bool):
            out[key] = float(np.mean([float(r[key]) for r in records]))
    worst = int(np.argmax([float(r["rms_position_error_mm"]) for r in records]))
    largest = int(np.argmax([float(r["max_position_error_mm"]) for r in records]))
    ended = [r for r in records if r["terminated"]]
    out.update(
        terminated=bool(ended),
        termination_reason=ended[0]["termination_reason"] if ended else None,
        terminated_paths=len(ended),
        paths=len(records),
        worst_path=worst,
        **{f"worst_{k}": float(records[worst][k]) for k in _WORST_KEYS},
        largest_max_position_error_mm=float(records[largest]["max_position_error_mm"]),
        largest_max_path=largest,
    )
    return out


# --- atomic files -----------------------------------------------------------------------------


# --- formats ----------------------------------------------------------------------------------


def _jsonable(value: Any) -> Any:
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN/inf
    return value


def read_scorecard(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The records of a ``scorecard.json`` (what ``to_json`` writes); ValueError naming the file
    when it cannot be read or is not one."""
    try:
        records = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as error:
        raise ValueError(f"{path}: cannot read it ({error.strerror or error})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"{path}: not a puma-eval scorecard.json ({error})") from None
    if not isinstance(records, list) or not all(isinstance(r, dict) and "controller" in r for r in records):
        raise ValueError(f"{path}: not a puma-eval scorecard.json (a list of records)")
    return records


def to_json(records: Sequence[Mapping[str, Any]]) -> str:
    return json.dumps([{k: _jsonable(v) for k, v in r.items()} for r in records], indent=2) + "\n"


def _columns(records: Iterable[Mapping[str, Any]]) -> list[str]:
    columns = list(REQUIRED_KEYS)
    for r in records:
        columns.extend(k for k in r if k not in columns)
    return columns


def to_csv(records: Sequence[Mapping[str, Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=_columns(records), lineterminator="\n")
    writer.writeheader()
    for r in records:
        writer.writerow({k: _jsonable(v) for k, v in r.items()})
    return buffer.getvalue()


# (header, record key, scale, format) of the Markdown table; every value is a mean over seeds.
_TABLE: tuple[tuple[str, str, float, str], ...] = (
    ("RMS pos [mm]", "rms_position_error_mm", 1.0, "{:.3f}"),
    ("max pos [mm]", "max_position_error_mm", 1.0, "{:.3f}"),
    ("RMS ori [mrad]", "rms_orientation_error_mrad", 1.0, "{:.3f}"),
    ("saturated [%]", "saturated_fraction", 100.0, "{:.1f}"),
    ("RMS τ [Nm]", "rms_torque_nm", 1.0, "{:.2f}"),
    ("Σ\\|Δτ\\| [Nm]", "torque_variation_nm", 1.0, "{:.0f}"),  # escaped pipes: one Markdown cell
    ("return", "return", 1.0, "{:.1f}"),
    ("steps", "steps", 1.0, "{:.0f}"),
    ("wall [s]", "wall_s", 1.0, "{:.2f}"),
)


def summarize(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Mean over seeds per (controller, scenario), in first-seen order; ``terminated`` becomes the
    count of episodes ended early out of ``episodes`` (one per seed; a path set's: one per path),
    and ``seeds`` the number of seeds."""
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["controller"], r["scenario"]), []).append(r)
    rows = []
    for (controller, scenario), group in groups.items():
        row: dict[str, Any] = {"controller": controller, "scenario": scenario, "seeds": len(group)}
        for _, key, _, _ in _TABLE:
            row[key] = float(np.mean([float(r[key]) for r in group]))
        if all("paths" in r for r in group):  # a path set: its paths' episodes, as the summary counts them
            row["terminated"] = sum(int(r["terminated_paths"]) for r in group)
            row["episodes"] = sum(int(r["paths"]) for r in group)
        else:
            row["terminated"], row["episodes"] = sum(bool(r["terminated"]) for r in group), len(group)
        worst = [float(r["worst_rms_position_error_mm"]) for r in group if "worst_rms_position_error_mm" in r]
        row["worst_rms_position_error_mm"] = max(worst) if worst else None
        rows.append(row)
    return rows


def to_markdown(records: Sequence[Mapping[str, Any]]) -> str:
    """The scorecard as a Markdown table: one row per controller x scenario, means over seeds."""
    header = ["controller", "scenario", "seeds", *(h for h, _, _, _ in _TABLE), "terminated", "worst path RMS [mm]"]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] * 3 + ["---:"] * (len(header) - 3)) + "|"]
    for row in summarize(records):
        cells = [row["controller"], row["scenario"], str(row["seeds"])]
        cells += [fmt.format(row[key] * scale) for _, key, scale, fmt in _TABLE]
        cells.append(f"{row['terminated']}/{row['episodes']}")
        worst = row["worst_rms_position_error_mm"]
        cells.append("–" if worst is None else f"{worst:.3f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


MARKDOWN_NOTE = """
Means over seeds per controller and scenario. Errors are measured after every env step (the reset
state is not counted): position = x-y distance of the tool tip from x_d, orientation = |alpha - alpha_d|.
saturated = share of steps with a joint at its torque limit; RMS τ over steps and joints of the
applied torque; Σ|Δτ| = sum over consecutive steps and joints of |τ_k - τ_(k-1)|; return = sum of the
env's rewards; terminated = episodes ended early out of all played (one per seed; a path set: one
per path and seed); wall = the batch's reset + steps over its envs. A path set (unseen_paths) is
one record per seed: means over its paths, and the worst path's RMS position error (the largest
over seeds).
"""


def write_scorecard(out: str | os.PathLike[str], records: Sequence[Mapping[str, Any]]) -> dict[str, Path]:
    """scorecard.json, scorecard.csv and scorecard.md in ``out``, written as one set: every target
    checked, each file written to a temporary name, and only then all moved over the old ones, so
    that a failed write leaves the folder's earlier scorecard as it was (and no temporary file)."""
    folder = Path(out)
    texts = {"json": to_json(records), "csv": to_csv(records), "md": to_markdown(records) + MARKDOWN_NOTE}
    targets = {kind: folder / f"scorecard.{kind}" for kind in texts}
    for target in targets.values():  # what would fail only at the replace, after another file was replaced
        if target.is_dir():
            raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(target))
    staged: list[Path] = []
    try:
        for kind, target in targets.items():
            staged.append(atomic_write_text(target.with_name(f".{target.name}.{os.getpid()}.staged"), texts[kind]))
        for temporary, target in zip(staged, targets.values(), strict=True):
            os.replace(temporary, target)
    except BaseException:
        for temporary in staged:
            temporary.unlink(missing_ok=True)
        raise
    return targets
