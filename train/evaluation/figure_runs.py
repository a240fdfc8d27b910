"""The closed-loop runs behind the seed's figures (B2c, the C3 kp sweep) and drawing them all.

The kp sweep's 20 runs are one batch (``SplitController``: each env its own gains); B2c is one
joint-space move on the plant without an env.

Plotting itself is ``train.evaluation.figures``; the scorecard's episodes are reused where a figure needs one.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from dataclasses import replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from controllers import make_controller
from puma_env.batch import machine_cores
from puma_env.model import load_model
from train.evaluation.batches import forked_worker, lost
from train.evaluation.episodes import Run, run_batch
from train.evaluation.progress import Progress
from train.evaluation.scenarios import Scenario, get_scenario
from train.evaluation.scorecard import EpisodeLog, episode_record
from train.evaluation.specs import ControllerSpec
from train.evaluation.split import SplitController

KP_SCALES: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 4.0)
KP_SWEEP_SCENARIOS: tuple[str, ...] = ("circle", "nominal")


def simulate_b2c(hold: float = 1.0, frame_skip: int = 10) -> Any:
    """B2c on the plant (no env: a joint-space move): spline-PD from q = 0 to the approach
    configuration, the controller at 1 / (frame_skip ms), for the move's duration plus ``hold`` s."""
    from puma_env.trajectories import APPROACH_CONFIGURATION, min_duration_spline
    from train.evaluation.figures import JointMoveLog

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


def run_kp_sweep(
    seed: int = 0,
    scales: Sequence[float] = KP_SCALES,
    scenarios: Sequence[str] = KP_SWEEP_SCENARIOS,
    progress: Progress | None = None,
) -> Any:
    """C3 "how does the error change with kp": OSC with s * kp and sqrt(s) * kv (the damping ratio
    of each decoupled axis stays that of the seed's gains), with and without friction compensation,
    on the C1 circle (the seed's task, with its velocity jump) and on C4 (no jump); all runs in
    one batch."""
    from train.evaluation.figures import KpSweep, SweepPoint

    base = make_controller("osc").config
    names = ("osc", "osc_friction")
    cases = [(scenario, name, float(s)) for name in names for scenario in scenarios for s in scales]
    parts, env_ids = [], []
    for name in names:  # one controller each, every env with its own gains
        ids = [k for k, case in enumerate(cases) if case[1] == name]
        ctrl = make_controller(name)
        kp, kv = np.asarray(ctrl.config.kp), np.asarray(ctrl.config.kv)
        ctrl.set_env_gains([cases[k][2] * kp for k in ids], [math.sqrt(cases[k][2]) * kv for k in ids])
        parts.append(ctrl)
        env_ids.append(ids)
    runs = [Run(get_scenario(scenario), seed) for scenario, _, _ in cases]
    logs = run_batch(ControllerSpec("osc"), runs, controller=SplitController(parts, env_ids), progress=progress)
    results: dict[tuple[str, str], list[SweepPoint]] = {(sc, nm): [] for sc in scenarios for nm in names}
    for (scenario, name, s), log in zip(cases, logs, strict=True):
        r = episode_record(log)
        results[(scenario, name)].append(
            SweepPoint(
                scale=s,
                rms_mm=r["rms_position_error_mm"],
                max_mm=r["max_position_error_mm"],
                saturated_fraction=r["saturated_fraction"],
                terminated=r["terminated"],
                steps=r["steps"],
            )
        )
    return KpSweep(kp=tuple(base.kp), kv=tuple(base.kv), results={k: tuple(v) for k, v in results.items()})


@contextlib.contextmanager
def beside(what: str, fn: Callable[..., Any], *args: Any) -> Iterator[Callable[[], Any]]:
    """``fn(*args)`` in a forked worker process while the caller goes on (with two cores or more;
    else it runs when its result is asked for); yields the function that returns the result, which
    raises ``WorkerLost`` (naming ``what`` the worker does) when the worker ends abruptly."""
    if machine_cores() < 2 or "fork" not in multiprocessing.get_all_start_methods():
        yield lambda: fn(*args)
        return
    with forked_worker() as pool:  # the caller's Ctrl-C ends the sweep too
        future = pool.submit(fn, *args)

        def result() -> Any:
            try:
                return future.result()
            except BrokenProcessPool:
                raise lost(what) from None

        yield result


def draw_kp_sweep(out: Path, seed: int) -> Path:
    """C3's kp sweep: its runs (one batch) and its figure, ``out/c3_kp_sweep.png``."""
    from train.evaluation import figures

    return figures.c3_kp_sweep(run_kp_sweep(seed), out / "c3_kp_sweep.png")


LAB_FIGURES: tuple[str, ...] = ("b1_joint_angles", "b2c_move", "c1_circle", "c4_beta", "c3_kp_sweep")
FIGURE_FILES: tuple[str, ...] = tuple(f"{name}.png" for name in (*LAB_FIGURES, "comparison"))


def remove_earlier_figures(out: Path, drawn: Sequence[Path]) -> list[str]:
    """Remove the figures an earlier run drew into ``out`` that this run did not (``drawn``): the
    folder's figures are then this run's, as its scorecard is. Returns the names removed."""
    kept = {path.resolve() for path in drawn}
    earlier = [out / name for name in FIGURE_FILES if (out / name).is_file() and (out / name).resolve() not in kept]
    for path in earlier:
        path.unlink()
    return [path.name for path in earlier]


def draw_figures(
    out: Path,
    specs: Sequence[ControllerSpec],
    scenarios: Sequence[Scenario],
    seed: int,
    logs: Mapping[tuple[str, str, int], EpisodeLog],
    lab: bool = True,
    progress: Progress | None = None,
) -> Iterator[Path]:
    """The seed's figures (``lab``) and the comparison of what was run, as PNGs in ``out``, each
    path as soon as its file is written (a run cut short names those); reuses the evaluation's
    episodes. The kp sweep runs in a second process while the others are drawn."""
    from train.evaluation import figures

    progress = Progress(enabled=False) if progress is None else progress
    progress.task("figures", (len(LAB_FIGURES) if lab else 0) + 1, unit="figure")
    sweep = beside("runs C3's kp sweep", draw_kp_sweep, out, seed) if lab else contextlib.nullcontext(lambda: None)
    with sweep as kp_sweep:
        if lab:
            yield figures.b1_joint_angles(out / "b1_joint_angles.png")
            progress.update()
            yield figures.b2c_move(simulate_b2c(), out / "b2c_move.png")
            progress.update()
            c1 = logs.get(("osc", "circle", seed))
            if c1 is None:  # OSC on C1 was not part of the evaluation
                (c1,) = run_batch(ControllerSpec("osc"), [Run(get_scenario("circle"), seed)])
            yield figures.c1_circle(c1, out / "c1_circle.png")
            progress.update()
            yield figures.c4_beta(out / "c4_beta.png")
            progress.update()
        compared = next((s for s in scenarios if s.name == "nominal"), scenarios[0])
        if compared.path_set is not None:  # every controller on the same path: the set's first
            compared = replace(compared, description=f"{compared.description}; its first path")
        compared_logs = [logs[(s.name, compared.name, seed)] for s in specs if (s.name, compared.name, seed) in logs]
        yield figures.comparison(compared_logs, compared, out / "comparison.png")
        progress.update()
        if lab:
            yield kp_sweep()
            progress.update()
