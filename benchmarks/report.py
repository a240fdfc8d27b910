"""The figures, the targets, the machine, the printed table and the JSON file."""

from __future__ import annotations

import json
import math
import os
import platform
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any, Literal

from puma_env.batch import machine_cores
from puma_env.files import atomic_write_text, file_path_problem
from puma_env.trajectories import JOINT_PRESET_NAMES, PRESET_NAMES

# Every figure a run produces, as a dotted path into the results (the quick-mode test checks them).
FIGURES: tuple[str, ...] = (
    "eval.osc_nominal.seconds",
    "eval.osc_nominal.ceiling_s",
    "eval.osc_nominal.over_ceiling",
    "ceiling.plant_mj_step_per_s",
    "ceiling.plant_nstep10_physics_steps_per_s",
    "ceiling.env_model_mj_step_per_s",
    "ceiling.env_model_nstep10_physics_steps_per_s",
    "ceiling.reacher_mj_step_per_s",
    "env_step.pumatrack_steps_per_s",
    "env_step.pumatrack_unwrapped_steps_per_s",
    "env_step.reacher_steps_per_s",
    "env_step.ratio_pumatrack_over_reacher",
    "env_step.pumatrack_us_per_step",
    "env_step.pumatrack_mj_step_us_per_step",
    "env_step.pumatrack_mj_step_plant_flags_us_per_step",
    "env_step.pumatrack_overhead_share",
    "env_step.pumatrack_rollout_us_per_step",
    "env_step.ratio_rollout_only_over_reacher",
    "env_step.pumatrack_python_us_per_step",
    "env_step.pumatrack_python_only_us_per_step",
    "env_step.python_over_python_only",
    "env_step.ratio_python_only_over_reacher",
    "env_step.wrapper_us_per_step",
    "env_step.reacher_us_per_step",
    "env_step.reacher_mj_step_us_per_step",
    "env_step.reacher_overhead_share",
    "closed_loop.osc.real_time_factor",
    "closed_loop.osc.controller_us_per_step",
    "closed_loop.osc.torques_to_action_us_per_step",
    "closed_loop.osc.env_step_us_per_step",
    "closed_loop.osc.mj_step_us_per_step",
    "closed_loop.osc.rms_position_error_mm",
    "closed_loop.spline_pd.real_time_factor",
    "closed_loop.spline_pd.controller_us_per_step",
    "closed_loop.spline_pd.torques_to_action_us_per_step",
    "closed_loop.spline_pd.env_step_us_per_step",
    "closed_loop.spline_pd.mj_step_us_per_step",
    "closed_loop.spline_pd.rms_position_error_mm",
    *(f"closed_loop.trajectory_sample_us.{name}" for name in PRESET_NAMES + JOINT_PRESET_NAMES),
    "vector.ceiling_steps_per_s",
    "vector.ceiling_one_thread_steps_per_s",
    "vector.ceiling_thread_speedup",
    "vector.ceiling_over_default_chunks",
    "vector.ceiling_real_time_factor",
    "vector.vector_steps_per_s",
    "vector.single_steps_per_s",
    "vector.reacher_steps_per_s",
    "vector.vector_over_ceiling",
    "vector.vector_rollout_us_per_step",
    "vector.vector_rollout_over_ceiling_time",
    "vector.vector_python_us_per_step",
    "vector.vector_python_only_us_per_step",
    "vector.vector_python_over_python_only",
    "vector.vector_over_ceiling_python_only",
    "vector.pause_us_per_step",
    "vector.vector_python_after_pause_us_per_step",
    "vector.vector_python_after_pause_over_python_only",
    "vector.vector_over_single",
    "vector.single_over_reacher",
    "vector.osc_closed_loop.real_time_factor",
    "vector.osc_closed_loop.over_ceiling",
    "vector.osc_closed_loop.ceiling_real_time_factor",
    "vector.osc_closed_loop.python_only_real_time_factor",
    "vector.osc_closed_loop.real_time_factor_python_as_alone",
    "vector.osc_closed_loop.over_ceiling_python_as_alone",
    "training.pumatrack_steps_per_s",
    "training.pumatrack_learning_steps_per_s",
    "training.reacher_steps_per_s",
    "training.reacher_learning_steps_per_s",
    "training.ratio_pumatrack_over_reacher",
    "training.pumatrack_gradient_steps_per_s",
    "training.reacher_gradient_steps_per_s",
    "training.gradient_ratio_pumatrack_over_reacher",
    "training.pumatrack_env_share",
    "training.reacher_env_share",
    "memory.peak_rss_mb",
    "memory.peak_rss_growth_in_rollout_mb",
    "memory.soak_rss_start_mb",
    "memory.soak_rss_end_mb",
    "memory.soak_rss_change_mb",
    "memory.vector_bytes_per_env_reset",
    "memory.vector_bytes_per_env_stepped",
)

SOAK_NOISE_MB = 1.0  # RSS changes below this are allocator noise (a few pages of arena slack)


@dataclass(frozen=True)
class Target:
    """A target: ``figure`` compared with ``threshold`` by ``op``."""

    name: str
    figure: str
    op: Literal[">=", "<="]
    threshold: float

    def met(self, value: float) -> bool:
        return value >= self.threshold if self.op == ">=" else value <= self.threshold


TARGETS: tuple[Target, ...] = (
    Target("vector env N=64 / rollout ceiling >= 0.8", "vector.vector_over_ceiling", ">=", 0.8),
    Target("vector env N=64 / single env >= 2.0", "vector.vector_over_single", ">=", 2.0),
    Target("single env / Reacher-v5 >= 0.6", "vector.single_over_reacher", ">=", 0.6),
    Target(
        "OSC closed loop, 64 seeds of C4, >= 500 x real time", "vector.osc_closed_loop.real_time_factor", ">=", 500.0
    ),
    Target("SAC on PumaTrack >= 0.95 x SAC on Reacher", "training.ratio_pumatrack_over_reacher", ">=", 0.95),
    Target(f"soak RSS change <= {SOAK_NOISE_MB:g} MiB", "memory.soak_rss_change_mb", "<=", SOAK_NOISE_MB),
    Target("puma-eval (default, figures included) <= 30 s", "eval.default.seconds", "<=", 30.0),
    Target("puma-eval --no-figures <= 15 s", "eval.no_figures.seconds", "<=", 15.0),
    Target("puma-eval --controllers osc --scenarios nominal <= 5 s", "eval.osc_nominal.seconds", "<=", 5.0),
)
# The full run's figures of puma-eval (the quick run times only the smallest command).
EVAL_FULL_FIGURES: tuple[str, ...] = tuple(
    f"eval.{name}.{key}" for name in ("default", "no_figures") for key in ("seconds", "ceiling_s", "over_ceiling")
)


def lookup(results: Mapping[str, Any], path: str) -> Any:
    """The value at a dotted path (KeyError when missing)."""
    value: Any = results
    for part in path.split("."):
        value = value[part]
    return value


def missing_figures(results: Mapping[str, Any]) -> list[str]:
    """Figures of the sections that ran that are absent or not a finite number."""
    missing = []
    full = results.get("meta", {}).get("mode") == "full"
    for path in (*FIGURES, *(EVAL_FULL_FIGURES if full else ())):
        if path.split(".")[0] not in results:  # a section left out with --only
            continue
        try:
            value = lookup(results, path)
        except (KeyError, TypeError):
            missing.append(path)
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            missing.append(path)
    return missing


def evaluate_targets(results: Mapping[str, Any]) -> list[dict[str, Any]]:
    out = []
    for target in TARGETS:
        try:
            value = float(lookup(results, target.figure))
        except (KeyError, TypeError):  # its section did not run (--only, or the quick mode)
            continue
        out.append(
            {"target": target.name, "figure": target.figure, "value": value, "op": target.op,
             "threshold": target.threshold, "met": target.met(value)}
        )  # fmt: skip
    return out


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "not installed"


def machine() -> dict[str, Any]:
    """The machine and the software versions."""
    return {
        "nproc": machine_cores(),
        "cpu_model": _cpu_model(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        **{p: _version(p) for p in ("mujoco", "gymnasium", "numpy", "torch", "stable-baselines3", "envpool")},
    }


def load_average() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def json_path_problem(path: Path) -> str | None:
    """Why ``--json PATH`` could not be written as a file, or None."""
    problem = file_path_problem("--json", path)
    return f"{problem}, e.g. {path / 'results.json'}" if problem and path.is_dir() else problem


def write_json(path: Path, results: Mapping[str, Any]) -> None:
    """Write atomically (``puma_env.files.atomic_write``)."""
    atomic_write_text(path, json.dumps(results, indent=2, sort_keys=False) + "\n")


# Rows of the printed table: (label, figure, unit, format).
_ROWS: tuple[tuple[str, str, str, str], ...] = (
    ("puma-eval (default, figures included)", "eval.default.seconds", "s", "{:.1f}"),
    ("  / its physics alone, one batch per controller", "eval.default.over_ceiling", "x", "{:.2f}"),
    ("puma-eval --no-figures", "eval.no_figures.seconds", "s", "{:.1f}"),
    ("  / its physics alone", "eval.no_figures.over_ceiling", "x", "{:.2f}"),
    ("puma-eval --controllers osc --scenarios nominal", "eval.osc_nominal.seconds", "s", "{:.1f}"),
    ("  / its physics alone", "eval.osc_nominal.over_ceiling", "x", "{:.2f}"),
    ("mj_step, plant (load_model())", "ceiling.plant_mj_step_per_s", "steps/s", "{:,.0f}"),
    ("mj_step nstep=10, plant", "ceiling.plant_nstep10_physics_steps_per_s", "physics steps/s", "{:,.0f}"),
    ("mj_step, env's model", "ceiling.env_model_mj_step_per_s", "steps/s", "{:,.0f}"),
    ("mj_step nstep=10, env's model", "ceiling.env_model_nstep10_physics_steps_per_s", "physics steps/s", "{:,.0f}"),
    ("mj_step, Reacher-v5's model", "ceiling.reacher_mj_step_per_s", "steps/s", "{:,.0f}"),
    ("PumaTrack-v0 env.step (gym.make)", "env_step.pumatrack_steps_per_s", "steps/s", "{:,.0f}"),
    ("PumaTrack-v0 unwrapped", "env_step.pumatrack_unwrapped_steps_per_s", "steps/s", "{:,.0f}"),
    ("Reacher-v5 env.step (gym.make)", "env_step.reacher_steps_per_s", "steps/s", "{:,.0f}"),
    ("PumaTrack / Reacher", "env_step.ratio_pumatrack_over_reacher", "x", "{:.3f}"),
    ("PumaTrack step", "env_step.pumatrack_us_per_step", "us", "{:.1f}"),
    ("  of which mj_step(nstep=10)", "env_step.pumatrack_mj_step_us_per_step", "us", "{:.1f}"),
    ("  (same physics, plant's flags)", "env_step.pumatrack_mj_step_plant_flags_us_per_step", "us", "{:.1f}"),
    ("  of which Gymnasium wrappers", "env_step.wrapper_us_per_step", "us", "{:.1f}"),
    ("  the same physics through mujoco.rollout (N = 1)", "env_step.pumatrack_rollout_us_per_step", "us", "{:.1f}"),
    ("  PumaTrack / Reacher if the step were only that", "env_step.ratio_rollout_only_over_reacher", "x", "{:.3f}"),
    ("  the rest (the env's Python), between physics calls", "env_step.pumatrack_python_us_per_step", "us", "{:.1f}"),
    ("  the same Python alone (physics taken out)", "env_step.pumatrack_python_only_us_per_step", "us", "{:.1f}"),
    ("  between physics calls / alone", "env_step.python_over_python_only", "x", "{:.2f}"),
    ("  PumaTrack / Reacher with no physics at all", "env_step.ratio_python_only_over_reacher", "x", "{:.3f}"),
    ("PumaTrack overhead share", "env_step.pumatrack_overhead_share", "", "{:.1%}"),
    ("Reacher step", "env_step.reacher_us_per_step", "us", "{:.1f}"),
    ("  of which mj_step(nstep=2)", "env_step.reacher_mj_step_us_per_step", "us", "{:.1f}"),
    ("Reacher overhead share", "env_step.reacher_overhead_share", "", "{:.1%}"),
    ("OSC nominal episode", "closed_loop.osc.real_time_factor", "x real time", "{:.1f}"),
    ("  controller call", "closed_loop.osc.controller_us_per_step", "us/step", "{:.1f}"),
    ("  torques_to_action", "closed_loop.osc.torques_to_action_us_per_step", "us/step", "{:.1f}"),
    ("  env.step", "closed_loop.osc.env_step_us_per_step", "us/step", "{:.1f}"),
    ("  of which mj_step", "closed_loop.osc.mj_step_us_per_step", "us/step", "{:.1f}"),
    ("  position RMS", "closed_loop.osc.rms_position_error_mm", "mm", "{:.3f}"),
    ("spline-PD nominal episode", "closed_loop.spline_pd.real_time_factor", "x real time", "{:.1f}"),
    ("  controller call", "closed_loop.spline_pd.controller_us_per_step", "us/step", "{:.1f}"),
    ("  torques_to_action", "closed_loop.spline_pd.torques_to_action_us_per_step", "us/step", "{:.1f}"),
    ("  env.step", "closed_loop.spline_pd.env_step_us_per_step", "us/step", "{:.1f}"),
    ("  position RMS", "closed_loop.spline_pd.rms_position_error_mm", "mm", "{:.3f}"),
    *(
        (f"trajectory.sample(t), scalar t, {name}", f"closed_loop.trajectory_sample_us.{name}", "us", "{:.1f}")
        for name in PRESET_NAMES + JOINT_PRESET_NAMES
    ),
    ("mujoco.rollout ceiling, N plants (batch rounds)", "vector.ceiling_steps_per_s", "env steps/s", "{:,.0f}"),
    ("  the same on one thread", "vector.ceiling_one_thread_steps_per_s", "env steps/s", "{:,.0f}"),
    ("  threads' speed-up", "vector.ceiling_thread_speedup", "x", "{:.2f}"),
    ("  one chunk per thread / MuJoCo's default chunks", "vector.ceiling_over_default_chunks", "x", "{:.2f}"),
    ("  ceiling as simulated / wall time", "vector.ceiling_real_time_factor", "x real time", "{:.0f}"),
    ("vector env, N envs", "vector.vector_steps_per_s", "env steps/s", "{:,.0f}"),
    ("single env (batch rounds)", "vector.single_steps_per_s", "steps/s", "{:,.0f}"),
    ("Reacher-v5 (batch rounds)", "vector.reacher_steps_per_s", "steps/s", "{:,.0f}"),
    ("vector env / rollout ceiling", "vector.vector_over_ceiling", "x", "{:.3f}"),
    ("  its mujoco.rollout calls per batch step", "vector.vector_rollout_us_per_step", "us", "{:.0f}"),
    ("  their time / the ceiling's", "vector.vector_rollout_over_ceiling_time", "x", "{:.2f}"),
    ("  the rest (the env's Python), between physics calls", "vector.vector_python_us_per_step", "us", "{:.0f}"),
    ("  the same Python alone (physics taken out)", "vector.vector_python_only_us_per_step", "us", "{:.0f}"),
    ("  between physics calls / alone", "vector.vector_python_over_python_only", "x", "{:.2f}"),
    ("  vector env / ceiling, its Python as fast as alone", "vector.vector_over_ceiling_python_only", "x", "{:.3f}"),
    ("  the same Python after sleeping a ceiling step", "vector.vector_python_after_pause_us_per_step", "us", "{:.0f}"),
    ("    after that sleep / alone", "vector.vector_python_after_pause_over_python_only", "x", "{:.2f}"),
    ("vector env / single env", "vector.vector_over_single", "x", "{:.2f}"),
    ("single env / Reacher-v5", "vector.single_over_reacher", "x", "{:.3f}"),
    ("OSC closed loop over N seeds of C4", "vector.osc_closed_loop.real_time_factor", "x real time", "{:.1f}"),
    ("  over the ceiling's real-time factor", "vector.osc_closed_loop.over_ceiling", "x", "{:.3f}"),
    (
        "  the ceiling of its N, simulated / wall time",
        "vector.osc_closed_loop.ceiling_real_time_factor",
        "x real time",
        "{:.0f}",
    ),
    (
        "  the OSC and the env alone (physics taken out)",
        "vector.osc_closed_loop.python_only_real_time_factor",
        "x real time",
        "{:.0f}",
    ),
    (
        "  were they as fast between physics calls",
        "vector.osc_closed_loop.real_time_factor_python_as_alone",
        "x real time",
        "{:.0f}",
    ),
    ("    over the ceiling's", "vector.osc_closed_loop.over_ceiling_python_as_alone", "x", "{:.3f}"),
    ("EnvPool Reacher-v5, N envs", "vector.envpool_steps_per_s", "env steps/s", "{:,.0f}"),
    (
        "  its ceiling (mujoco.rollout, N plants, threads = cores)",
        "vector.envpool_ceiling_steps_per_s",
        "env steps/s",
        "{:,.0f}",
    ),
    ("  EnvPool / its ceiling", "vector.envpool_over_ceiling", "x", "{:.3f}"),
    ("  its ceiling's threads' speed-up", "vector.envpool_ceiling_thread_speedup", "x", "{:.2f}"),
    (
        "  cores x mj_step / frame_skip (the older ceiling)",
        "vector.envpool_cores_mj_step_steps_per_s",
        "env steps/s",
        "{:,.0f}",
    ),
    ("  EnvPool / the older ceiling", "vector.envpool_over_cores_mj_step", "x", "{:.3f}"),
    ("SAC PumaTrack (whole run)", "training.pumatrack_steps_per_s", "steps/s", "{:.1f}"),
    ("SAC PumaTrack (learning)", "training.pumatrack_learning_steps_per_s", "steps/s", "{:.1f}"),
    ("SAC Reacher (whole run)", "training.reacher_steps_per_s", "steps/s", "{:.1f}"),
    ("SAC Reacher (learning)", "training.reacher_learning_steps_per_s", "steps/s", "{:.1f}"),
    (
        "SAC PumaTrack / Reacher (learning, median of paired rounds)",
        "training.ratio_pumatrack_over_reacher",
        "x",
        "{:.3f}",
    ),
    ("  its range over the rounds", "training.ratio_pumatrack_over_reacher_range", "x", "{0[0]:.3f}-{0[1]:.3f}"),
    ("  rounds", "training.rounds", "", "{:d}"),
    ("  learner alone, PumaTrack", "training.pumatrack_gradient_steps_per_s", "gradient steps/s", "{:.1f}"),
    ("  learner alone, Reacher", "training.reacher_gradient_steps_per_s", "gradient steps/s", "{:.1f}"),
    ("  learner alone, PumaTrack / Reacher", "training.gradient_ratio_pumatrack_over_reacher", "x", "{:.3f}"),
    ("  env share of SAC time, PumaTrack", "training.pumatrack_env_share", "", "{:.1%}"),
    ("  env share of SAC time, Reacher", "training.reacher_env_share", "", "{:.1%}"),
    ("peak RSS, rollout", "memory.peak_rss_mb", "MiB", "{:.1f}"),
    ("  peak growth during the rollout", "memory.peak_rss_growth_in_rollout_mb", "MiB", "{:.2f}"),
    ("soak RSS start", "memory.soak_rss_start_mb", "MiB", "{:.2f}"),
    ("soak RSS end", "memory.soak_rss_end_mb", "MiB", "{:.2f}"),
    ("soak RSS change", "memory.soak_rss_change_mb", "MiB", "{:+.2f}"),
)


def table(results: Mapping[str, Any]) -> str:
    """Markdown table of every figure, then the targets. A quick run leaves out the figures it does
    not measure (``EVAL_FULL_FIGURES``) and judges no target: its sizes are not the targets'."""
    quick = results.get("meta", {}).get("mode") == "quick"
    lines = ["| figure | value | unit |", "|---|---:|---|"]
    for label, path, unit, fmt in _ROWS:
        if path.split(".")[0] not in results:  # a section left out with --only
            continue
        if quick and path in EVAL_FULL_FIGURES:
            continue
        try:
            value = fmt.format(lookup(results, path))
        except (KeyError, TypeError):
            value = "missing"
        lines.append(f"| {label} | {value} | {unit} |")
    if quick:
        lines += ["", "| target | value at the quick sizes | met |", "|---|---:|---|"]
    else:
        lines += ["", "| target | value | met |", "|---|---:|---|"]
    for t in results.get("targets", []):
        verdict = "not judged (quick sizes)" if quick else "yes" if t["met"] else "NO"
        lines.append(f"| {t['target']} | {t['value']:.3g} | {verdict} |")
    return "\n".join(lines)
