"""``puma-eval``: run controllers x scenarios x seeds on ``PumaTrack-v0`` and score them.

With no arguments: the four analytic baselines (and any shipped SAC policy) on the default
scenarios, one seed; prints the scorecard (Markdown) and writes scorecard.json / .csv / .md and the
seed's figures to a fresh folder ``runs/eval-YYYYmmdd-HHMMSS``. ``puma-eval --help`` lists the names.

One episode: ``env = gym.make("PumaTrack-v0", **scenario kwargs)``, ``reset(seed=seed)``, then per
step the controller's torque ``ctrl(info["time"], info["q"], info["dq"])`` as the normalized action
(SAC: ``model.predict(obs, deterministic=True)``) until the env terminates or truncates. The
metrics (``train.scorecard``) use the info of every step, not the reset state; ``wall_s`` times
reset and steps (not the env's construction).

SAC policies: ``policies/<name>/model.zip`` in the repository (shipped ones) and any ``--sac PATH``
(named after the model's folder). A ``config.yaml`` beside the model (the resolved training config)
gives the action mode: ``env.action_mode``, and for ``residual`` ``env.residual_controller`` and
``env.residual_scale``; also the control rate (``env.frame_skip`` / ``env.control_dt``) the policy
was trained at. Everything else comes from the scenario (trajectory, payload, friction, noise,
reward), so that every controller is scored on the same plant; domain-randomization ranges of the
training config are not used.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import math
import os
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from datetime import datetime
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import gymnasium as gym
import mujoco
import numpy as np

import puma_env
import train
from controllers import OperationalSpaceController, make_controller, torques_to_action
from puma_env.model import load_model
from train.scenarios import DEFAULT_SCENARIOS, SCENARIO_NAMES, SCENARIOS, Scenario, get_scenario
from train.scorecard import EpisodeLog, atomic_write_bytes, episode_record, to_json, to_markdown, write_scorecard

BASELINES: tuple[str, ...] = ("osc", "osc_friction", "jacobian_transpose", "spline_pd")
POLICIES_DIR = Path(train.__file__).resolve().parents[1] / "policies"
SHIPPED_POLICIES: tuple[str, ...] = ("sac_torque", "sac_residual")
ActionMode = Literal["torque", "residual"]
Kind = Literal["analytic", "sac"]
# Keys of a policy's training config (``env`` section) that define how the policy acts; the
# scenario defines everything else.
_POLICY_ENV_KEYS = ("action_mode", "residual_controller", "residual_scale", "frame_skip", "control_dt")

VIDEO_FPS = 25
VIDEO_SIZE = (320, 240)


class UsageError(ValueError):
    """A bad command line: reported on one line, exit code 2."""


@dataclass(frozen=True)
class ControllerSpec:
    """A controller by name: an analytic baseline (``controllers.make_controller(name)``) or a SAC
    model with the env settings it acts under (``env_overrides``: action mode, control rate)."""

    name: str
    kind: Kind = "analytic"
    path: Path | None = None
    env_overrides: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "env_overrides", MappingProxyType(dict(self.env_overrides)))

    @property
    def action_mode(self) -> ActionMode:
        return self.env_overrides.get("action_mode", "torque")

    def describe(self) -> str:
        if self.kind == "analytic":
            return self.name
        mode = self.action_mode
        if mode == "residual":
            base = self.env_overrides.get("residual_controller", "osc")
            mode += f" on {base}, scale {self.env_overrides.get('residual_scale', 0.1)}"
        return f"{self.name} (SAC, {mode}, {self.path})"


# --- SAC policies -----------------------------------------------------------------------------


def sb3_available() -> bool:
    return importlib.util.find_spec("stable_baselines3") is not None


def _read_policy_config(model_path: Path) -> dict[str, Any]:
    """The ``env`` overrides from ``config.yaml`` beside a model, or in the run folder above a
    ``best/`` or ``checkpoints/`` model of ``puma-train``; empty when there is none (torque mode)."""
    config_path = model_path.parent / "config.yaml"
    if not config_path.is_file() and model_path.parent.name in ("best", "checkpoints"):
        config_path = model_path.parent.parent / "config.yaml"
    if not config_path.is_file():
        return {}
    import yaml

    try:
        config = yaml.safe_load(config_path.read_text()) or {}
    except yaml.YAMLError as error:
        raise UsageError(f"{config_path}: not valid YAML ({error})") from None
    env = config.get("env", {}) if isinstance(config, Mapping) else {}
    if not isinstance(env, Mapping):
        raise UsageError(f"{config_path}: 'env' must be a mapping, got {type(env).__name__}")
    overrides = {k: env[k] for k in _POLICY_ENV_KEYS if env.get(k) is not None}
    mode = overrides.get("action_mode", "torque")
    if mode not in ("torque", "residual"):
        raise UsageError(f"{config_path}: env.action_mode must be 'torque' or 'residual', got {mode!r}")
    if mode == "residual":
        overrides.setdefault("residual_controller", "osc")
        base = overrides["residual_controller"]
        if base not in BASELINES:
            raise UsageError(f"{config_path}: env.residual_controller {base!r} is not one of {', '.join(BASELINES)}")
    else:  # a torque-mode policy ignores any residual settings
        overrides.pop("residual_controller", None)
        overrides.pop("residual_scale", None)
    return overrides


def sac_spec(model_path: str | os.PathLike[str], name: str | None = None) -> ControllerSpec:
    """A SAC model.zip as a controller; its name defaults to the model's folder name."""
    path = Path(model_path).expanduser().resolve()
    if not path.is_file():
        raise UsageError(f"--sac {model_path}: no such model file (expected a SB3 model.zip)")
    return ControllerSpec(name or path.parent.name, "sac", path, _read_policy_config(path))


def discover_policies(folder: Path = POLICIES_DIR) -> tuple[list[ControllerSpec], list[str]]:
    """The shipped policies ``folder/<name>/model.zip`` (none when the folder does not exist), and
    one note per policy skipped for an unreadable config.yaml."""
    specs, notes = [], []
    if folder.is_dir():
        for path in sorted(folder.glob("*/model.zip")):
            try:
                specs.append(sac_spec(path))
            except (UsageError, OSError) as error:
                notes.append(f"skipping policy {path.parent.name}: {error}")
    return specs, notes


# --- episodes ---------------------------------------------------------------------------------


def env_kwargs(spec: ControllerSpec, scenario: Scenario) -> dict[str, Any]:
    """Scenario kwargs plus the policy's action mode and control rate; the plant is the scenario's."""
    kwargs = scenario.make_kwargs()
    overrides = dict(spec.env_overrides)
    base = overrides.pop("residual_controller", None)
    if overrides.get("action_mode") == "residual":
        overrides["residual_controller"] = make_controller(base or "osc")
    for key, value in overrides.items():
        kwargs.setdefault(key, value)
    return kwargs


Policy = Callable[[np.ndarray, Mapping[str, Any]], np.ndarray]


def _analytic_policy(ctrl: Any, limits: np.ndarray) -> Policy:
    def act(obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        return torques_to_action(ctrl(info["time"], info["q"], info["dq"]), limits)

    return act


def _sac_policy(model: Any) -> Policy:
    def act(obs: np.ndarray, info: Mapping[str, Any]) -> np.ndarray:
        return model.predict(obs, deterministic=True)[0]

    return act


def load_sac(spec: ControllerSpec) -> Any:
    from stable_baselines3 import SAC

    return SAC.load(str(spec.path), device="cpu")


def run_episode(
    spec: ControllerSpec,
    scenario: Scenario,
    seed: int,
    model: Any = None,
    controller: Any = None,
    frames: list[np.ndarray] | None = None,
    frame_every: int = 4,
) -> EpisodeLog:
    """One episode of ``spec`` on ``scenario``. ``model``: the loaded SAC model of a SAC spec;
    ``controller``: an analytic controller to use instead of ``make_controller(spec.name)``
    (e.g. with other gains); ``frames``: when given, rgb_array frames of every ``frame_every``-th
    step (and the reset state) are appended to it."""
    kwargs = env_kwargs(spec, scenario)
    if frames is not None:
        kwargs.update(render_mode="rgb_array", width=VIDEO_SIZE[0], height=VIDEO_SIZE[1])
    env = gym.make(puma_env.ENV_ID, **kwargs)
    if frames is not None:
        # No multisampling: 3x faster with software OpenGL (EGL on llvmpipe), before the first render.
        env.unwrapped.model.vis.quality.offsamples = 0
    try:
        if spec.kind == "sac" and model is None:
            raise ValueError(f"controller {spec.name!r} is a SAC policy: pass its loaded model")
        ctrl = None
        if spec.kind == "analytic":
            ctrl = controller if controller is not None else make_controller(spec.name)
        start = time.perf_counter()  # the episode: reset, controller reset, steps
        obs, info = env.reset(seed=int(seed))
        if ctrl is None:
            act = _sac_policy(model)
        else:
            ctrl.reset(env.unwrapped.trajectory)
            act = _analytic_policy(ctrl, env.unwrapped.torque_limits)
        if frames is not None:
            frames.append(env.render())
        keys = ("time", "q", "dq", "x", "x_desired", "torque", "saturated", "position_error", "orientation_error")
        steps: dict[str, list[Any]] = {k: [] for k in keys}
        rewards: list[float] = []
        terminated = truncated = False
        while not (terminated or truncated):
            obs, reward, terminated, truncated, info = env.step(act(obs, info))
            for k in keys:
                steps[k].append(info[k])
            rewards.append(reward)
            if frames is not None and len(rewards) % frame_every == 0:
                frames.append(env.render())
        wall = time.perf_counter() - start
    finally:
        env.close()
    return EpisodeLog(
        controller=spec.name,
        scenario=scenario.name,
        seed=int(seed),
        t=np.array(steps["time"]),
        q=np.array(steps["q"]),
        dq=np.array(steps["dq"]),
        x=np.array(steps["x"]),
        x_desired=np.array(steps["x_desired"]),
        torque=np.array(steps["torque"]),
        saturated=np.array(steps["saturated"], dtype=bool),
        position_error=np.array(steps["position_error"]),
        orientation_error=np.array(steps["orientation_error"]),
        reward=np.array(rewards),
        terminated=bool(terminated),
        termination_reason=info.get("termination_reason"),
        wall_s=wall,
    )


# --- figure data: the runs behind the seed's figures ------------------------------------------


def simulate_b2c(hold: float = 1.0, frame_skip: int = 10) -> Any:
    """B2c on the plant (no env: a joint-space move): spline-PD from q = 0 to the approach
    configuration, the controller at 1 / (frame_skip ms), for the move's duration plus ``hold`` s."""
    from puma_env.trajectories import APPROACH_CONFIGURATION, min_duration_spline
    from train.figures import JointMoveLog

    model = load_model()
    data = mujoco.MjData(model)
    trajectory = min_duration_spline(np.zeros(3), APPROACH_CONFIGURATION)
    ctrl = make_controller("spline_pd")
    ctrl.reset(trajectory)
    n = round((trajectory.duration + hold) / (frame_skip * model.opt.timestep))
    t, q, q_d, tau = np.empty(n + 1), np.empty((n + 1, 3)), np.empty((n + 1, 3)), np.zeros((n + 1, 3))
    for k in range(n + 1):
        t[k], q[k] = data.time, data.qpos
        q_d[k] = trajectory.sample(float(data.time))[0]
        if k == n:
            tau[k] = tau[k - 1]
            break
        tau[k] = ctrl(float(data.time), data.qpos.copy(), data.qvel.copy())
        data.ctrl[:] = tau[k]
        mujoco.mj_step(model, data, nstep=frame_skip)
    return JointMoveLog(t=t, q=q, q_desired=q_d, torque=tau, move_duration=trajectory.duration)


KP_SCALES: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 4.0)
KP_SWEEP_SCENARIOS: tuple[str, ...] = ("circle", "nominal")


def run_kp_sweep(
    seed: int = 0, scales: Sequence[float] = KP_SCALES, scenarios: Sequence[str] = KP_SWEEP_SCENARIOS
) -> Any:
    """C3 "how does the error change with kp": OSC with s * kp and sqrt(s) * kv (the damping ratio
    of each decoupled axis stays that of the seed's gains), with and without friction compensation,
    on the C1 circle (the seed's task, with its velocity jump) and on C4 (no jump)."""
    from train.figures import KpSweep, SweepPoint

    base = make_controller("osc").config
    results: dict[tuple[str, str], tuple[SweepPoint, ...]] = {}
    for scenario in scenarios:
        for name in ("osc", "osc_friction"):
            config = make_controller(name).config
            points = []
            for s in scales:
                kp, kv = s * np.asarray(config.kp), math.sqrt(s) * np.asarray(config.kv)
                ctrl = OperationalSpaceController(replace(config, kp=tuple(kp), kv=tuple(kv)))
                log = run_episode(ControllerSpec(name), get_scenario(scenario), seed, controller=ctrl)
                r = episode_record(log)
                points.append(
                    SweepPoint(
                        scale=float(s),
                        rms_mm=r["rms_position_error_mm"],
                        max_mm=r["max_position_error_mm"],
                        saturated_fraction=r["saturated_fraction"],
                        terminated=r["terminated"],
                        steps=r["steps"],
                    )
                )
            results[(scenario, name)] = tuple(points)
    return KpSweep(kp=tuple(base.kp), kv=tuple(base.kv), results=results)


# --- the run ----------------------------------------------------------------------------------


class _Progress:
    """tqdm on stderr when importable (shown after 2 s), else a plain line per run after 2 s."""

    def __init__(self, total: int, quiet: bool) -> None:
        self.total, self.done, self.start, self.quiet = total, 0, time.perf_counter(), quiet
        self._bar = None
        if not quiet and importlib.util.find_spec("tqdm") is not None:
            from tqdm import tqdm

            self._bar = tqdm(total=total, unit="run", file=sys.stderr, delay=2.0, leave=False)

    def begin(self, label: str) -> None:
        """Announce the run that starts now."""
        if self._bar is not None:
            self._bar.set_postfix_str(label, refresh=False)  # refresh=True would bypass the 2 s delay
        elif not self.quiet and time.perf_counter() - self.start > 2.0:
            print(f"[{self.done + 1}/{self.total}] {label}", file=sys.stderr)

    def update(self) -> None:
        self.done += 1
        if self._bar is not None:
            self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def evaluate(
    specs: Sequence[ControllerSpec],
    scenarios: Sequence[Scenario],
    seeds: Sequence[int],
    progress: bool = True,
) -> tuple[list[dict[str, Any]], dict[tuple[str, str, int], EpisodeLog]]:
    """Every (controller, scenario, seed) episode: the scorecard records and the logs."""
    models = {s.name: load_sac(s) for s in specs if s.kind == "sac"}
    bar = _Progress(len(specs) * len(scenarios) * len(seeds), quiet=not progress)
    records, logs = [], {}
    try:
        for spec in specs:
            for scenario in scenarios:
                for seed in seeds:
                    bar.begin(f"{spec.name} {scenario.name} seed {seed}")
                    log = run_episode(spec, scenario, seed, model=models.get(spec.name))
                    logs[(spec.name, scenario.name, seed)] = log
                    records.append(episode_record(log))
                    bar.update()
    finally:
        bar.close()
    return records, logs


def draw_figures(
    out: Path,
    specs: Sequence[ControllerSpec],
    scenarios: Sequence[Scenario],
    seed: int,
    logs: Mapping[tuple[str, str, int], EpisodeLog],
) -> list[Path]:
    """The seed's figures and the comparison, as PNGs in ``out``; reuses the evaluation's episodes."""
    from train import figures

    paths = [figures.b1_joint_angles(out / "b1_joint_angles.png")]
    paths.append(figures.b2c_move(simulate_b2c(), out / "b2c_move.png"))
    c1 = logs.get(("osc", "circle", seed))
    if c1 is None:  # OSC on C1 was not part of the evaluation
        c1 = run_episode(ControllerSpec("osc"), get_scenario("circle"), seed)
    paths.append(figures.c1_circle(c1, out / "c1_circle.png"))
    paths.append(figures.c4_beta(out / "c4_beta.png"))
    paths.append(figures.c3_kp_sweep(run_kp_sweep(seed), out / "c3_kp_sweep.png"))
    names = [s.name for s in scenarios]
    compared = "nominal" if "nominal" in names else names[0]
    paths.append(
        figures.comparison(
            [logs[(s.name, compared, seed)] for s in specs], get_scenario(compared), out / "comparison.png"
        )
    )
    return paths


def check_video_path(path: Path) -> str:
    """The video's suffix (.gif or .mp4), or UsageError when it cannot be written."""
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise UsageError(f"--video {path}: the file must end in .gif or .mp4")
    if importlib.util.find_spec("imageio") is None:
        raise UsageError(f"--video {path}: needs imageio (pip install 'puma-env[plot]')")
    if suffix == ".mp4" and not any(importlib.util.find_spec(m) for m in ("imageio_ffmpeg", "av")):
        raise UsageError(f"--video {path}: MP4 needs imageio-ffmpeg or av (pip install imageio-ffmpeg); .gif works")
    if not os.environ.get("MUJOCO_GL") and not os.environ.get("DISPLAY"):
        # MuJoCo's default (GLFW) needs a display; choosing a backend is the caller's call.
        raise UsageError(f"--video {path}: no display; on a headless machine run with MUJOCO_GL=egl (or osmesa)")
    return suffix


def write_video(path: Path, spec: ControllerSpec, scenario: Scenario, seed: int, model: Any = None) -> Path:
    """A GIF (or MP4, when imageio has an ffmpeg backend) of one rollout at 25 fps, 320 x 240."""
    import imageio.v3 as iio

    suffix = check_video_path(path)
    frames: list[np.ndarray] = []
    probe = gym.make(puma_env.ENV_ID, **env_kwargs(spec, scenario))
    control_rate = 1.0 / probe.unwrapped.dt
    probe.close()
    run_episode(spec, scenario, seed, model=model, frames=frames, frame_every=max(1, round(control_rate / VIDEO_FPS)))
    if suffix == ".gif":
        # duration per frame in ms; loop=0 repeats forever
        data = iio.imwrite("<bytes>", np.stack(frames), extension=".gif", duration=1000 / VIDEO_FPS, loop=0)
    else:
        try:
            data = iio.imwrite("<bytes>", np.stack(frames), extension=".mp4", fps=VIDEO_FPS)
        except Exception as error:  # imageio raises various types when no ffmpeg/pyav backend is installed
            raise UsageError(
                f"--video {path}: cannot write MP4 ({error}); install imageio-ffmpeg or use .gif"
            ) from None
    return atomic_write_bytes(path, data)


# --- command line -----------------------------------------------------------------------------


def _epilog(shipped: Sequence[ControllerSpec]) -> str:
    sac = ", ".join(s.name for s in shipped) or f"none shipped yet (looked for {POLICIES_DIR}/<name>/model.zip)"
    lines = ["controllers:", f"  baselines: {', '.join(BASELINES)}", f"  SAC policies: {sac}", "scenarios:"]
    lines += [f"  {s.name:<13} {s.description}" for s in SCENARIOS.values()]
    lines += [
        f"default: all controllers on {', '.join(DEFAULT_SCENARIOS)}, seed 0 (about a minute on 2 cores)",
        "metrics: see train/scorecard.py; errors are measured after every env step (not at reset)",
    ]
    return "\n".join(lines)


def build_parser(shipped: Sequence[ControllerSpec] = ()) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="puma-eval",
        description="Score controllers on PumaTrack-v0 scenarios (scorecard JSON/CSV/Markdown) and draw "
        "the lab report's figures.",
        epilog=_epilog(shipped),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--controllers",
        nargs="+",
        metavar="NAME",
        help="controllers to run, space- or comma-separated (default: all baselines and found SAC policies)",
    )
    parser.add_argument(
        "--scenarios",
        nargs="+",
        metavar="NAME",
        help=f"scenarios, space- or comma-separated, or 'all' (default: {','.join(DEFAULT_SCENARIOS)})",
    )
    seeds = parser.add_mutually_exclusive_group()
    seeds.add_argument("--seeds", nargs="+", type=int, metavar="SEED", help="env reset seeds (default: 0)")
    seeds.add_argument("--n-seeds", type=int, metavar="N", help="seeds 0 .. N-1")
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="output folder (default: a new runs/eval-YYYYmmdd-HHMMSS; an existing folder given here "
        "is written into, each file replaced atomically)",
    )
    parser.add_argument(
        "--sac",
        action="append",
        default=[],
        metavar="PATH",
        help="a SB3 SAC model.zip to add (repeatable); named after its folder; config.yaml beside it "
        "gives the action mode",
    )
    parser.add_argument(
        "--video",
        type=Path,
        metavar="PATH",
        help="also write a .gif (or .mp4 with an ffmpeg backend) of OSC (else the first controller) "
        "on the first scenario, 25 fps, 320x240 (software rendering: about 0.1 s per frame, "
        "so 20 s of C4 take about a minute)",
    )
    parser.add_argument("--json", action="store_true", help="print the scorecard as JSON on stdout (only JSON)")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures (faster)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _names(values: Sequence[str] | None) -> list[str] | None:
    if values is None:
        return None
    return [n.strip() for v in values for n in v.split(",") if n.strip()]


def select_controllers(
    names: Sequence[str] | None, shipped: Sequence[ControllerSpec], extra: Sequence[ControllerSpec], has_sb3: bool
) -> tuple[list[ControllerSpec], list[str]]:
    """The controller specs to run and notes to print (skipped SAC policies)."""
    available = {n: ControllerSpec(n) for n in BASELINES}
    for spec in [*shipped, *extra]:
        if spec.name in available and available[spec.name].path != spec.path:
            raise UsageError(f"two controllers are named {spec.name!r} ({available[spec.name].path}, {spec.path})")
        available[spec.name] = spec
    if names is None:
        chosen = list(available.values())
    else:
        unknown = [n for n in names if n not in available]
        if unknown:
            raise UsageError(f"unknown controller(s) {', '.join(unknown)}; valid: {', '.join(available)}")
        chosen = [available[n] for n in dict.fromkeys(names)]
        chosen += [s for s in extra if s not in chosen]  # --sac models are always run
    notes = []
    if not has_sb3 and any(s.kind == "sac" for s in chosen):
        skipped = ", ".join(s.name for s in chosen if s.kind == "sac")
        notes.append(f"stable_baselines3 is not installed (pip install 'puma-env[rl]'): skipping SAC {skipped}")
        chosen = [s for s in chosen if s.kind != "sac"]
    return chosen, notes


def select_scenarios(names: Sequence[str] | None) -> list[Scenario]:
    if names is None:
        return [SCENARIOS[n] for n in DEFAULT_SCENARIOS]
    if names == ["all"]:
        return list(SCENARIOS.values())
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        raise UsageError(f"unknown scenario(s) {', '.join(unknown)}; valid: {', '.join(SCENARIO_NAMES)}, all")
    return [SCENARIOS[n] for n in dict.fromkeys(names)]


def fresh_out_dir(root: Path = Path("runs")) -> Path:
    """runs/eval-YYYYmmdd-HHMMSS, with a -2, -3 ... suffix if that folder exists (never reused)."""
    stem = f"eval-{datetime.now():%Y%m%d-%H%M%S}"
    for k in range(1, 1000):
        candidate = root / (stem if k == 1 else f"{stem}-{k}")
        try:
            candidate.mkdir(parents=True, exist_ok=False)
            return candidate
        except FileExistsError:
            continue
    raise RuntimeError(f"could not create a fresh folder {root / stem}-N")


@contextlib.contextmanager
def _stdout_to_stderr(enabled: bool) -> Iterator[None]:
    """In --json mode nothing but the JSON may reach stdout (libraries print, too)."""
    if not enabled:
        yield
        return
    with contextlib.redirect_stdout(sys.stderr):
        yield


def main(argv: Sequence[str] | None = None) -> int:
    shipped, discovery_notes = discover_policies()
    args = build_parser(shipped).parse_args(argv)
    say: Callable[[str], None] = (lambda m: print(m, file=sys.stderr)) if args.json else print
    try:
        extra = [sac_spec(p) for p in args.sac]
        specs, notes = select_controllers(_names(args.controllers), shipped, extra, sb3_available())
        scenarios = select_scenarios(_names(args.scenarios))
        if args.n_seeds is not None and args.n_seeds < 1:
            raise UsageError(f"--n-seeds must be >= 1, got {args.n_seeds}")
        seeds = list(range(args.n_seeds)) if args.n_seeds else list(dict.fromkeys(args.seeds or [0]))
        if any(s < 0 for s in seeds):
            raise UsageError(f"--seeds must be integers >= 0, got {seeds}")
        if args.video is not None:
            check_video_path(args.video)
        if not specs:
            raise UsageError("no controller left to run")
    except UsageError as error:
        print(f"puma-eval: error: {error}", file=sys.stderr)
        return 2
    for note in [*discovery_notes, *notes]:
        say(note)
    for spec in specs:
        if spec.kind == "sac":
            say(f"SAC policy {spec.describe()}")

    start = time.perf_counter()
    out = args.out if args.out is not None else fresh_out_dir()
    out.mkdir(parents=True, exist_ok=True)
    with _stdout_to_stderr(args.json):
        if specs and any(s.kind == "sac" for s in specs):
            import torch

            torch.set_num_threads(1)  # one small MLP per step: threads only add overhead here
        records, logs = evaluate(specs, scenarios, seeds, progress=not args.no_progress)
        written = list(write_scorecard(out, records).values())
        if not args.no_figures:
            written += draw_figures(out, specs, scenarios, seeds[0], logs)
        if args.video is not None:
            video_spec = next((s for s in specs if s.name == "osc"), specs[0])
            model = load_sac(video_spec) if video_spec.kind == "sac" else None
            written.append(write_video(args.video, video_spec, scenarios[0], seeds[0], model))
    elapsed = time.perf_counter() - start
    if args.json:
        sys.stdout.write(to_json(records))
        sys.stdout.flush()
    else:
        print(to_markdown(records))
    names = ", ".join(p.name if p.parent.resolve() == out.resolve() else str(p) for p in written)
    say(f"wrote {len(written)} files to {out} in {elapsed:.1f} s: {names}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
