"""How much memory a run's episode logs take, checked before the run starts.

Every episode of a batch logs each step's ``LOGGED`` info and its reward (``run_batch``), in arrays
of the batch's longest episode, and the scorecard reads them after the last batch: a run keeps
``sum over batches of envs x longest episode x STEP_BYTES`` bytes. That is a lower bound of what the
run needs (the envs, the controllers and the libraries come on top), so a run whose logs alone do
not fit in the memory the machine has available (``puma_env.memory.available_memory``) is refused
before it starts, where it would otherwise grow until the system killed it (``--n-seeds 100000``).
"""

from __future__ import annotations

from collections.abc import Sequence

from puma_env.model import load_model
from puma_env.options import make_trajectory, resolve_frame_skip
from train.evaluation.episodes import PER_ENV_DEFAULTS, batch_jobs, scenario_runs
from train.evaluation.scenarios import Scenario
from train.evaluation.specs import ControllerSpec

# Float64 entries of one step's log: LOGGED's info keys but ``saturated`` (3 bools), and the reward.
STEP_FLOATS = {
    "time": 1, "q": 3, "dq": 3, "x": 3, "x_desired": 3, "torque": 3, "position_error": 1, "orientation_error": 1,
    "reward": 1,
}  # fmt: skip
STEP_BYTES = 8 * sum(STEP_FLOATS.values()) + 3


def episode_steps(scenario: Scenario, spec: ControllerSpec, timestep: float) -> int:
    """Control steps of one episode of ``scenario`` for ``spec``: the trajectory's duration over the
    control step (a learned policy's own, from its training config, where it set one) of physics
    steps of ``timestep`` [s]."""
    kwargs = {**dict(spec.env_overrides), **scenario.env_kwargs}
    duration = float(make_trajectory(kwargs.get("trajectory", PER_ENV_DEFAULTS["trajectory"])).duration)
    skip = resolve_frame_skip(kwargs.get("frame_skip"), kwargs.get("control_dt"), timestep)  # as the env does
    return round(duration / (skip * timestep))


def log_bytes(specs: Sequence[ControllerSpec], scenarios: Sequence[Scenario], n_seeds: int) -> int:
    """The bytes of the logs a run of ``specs`` x ``scenarios`` x ``n_seeds`` seeds keeps: per batch
    (``batch_jobs``: a group of controllers on the runs whose shared env arguments agree, as
    ``evaluate`` plays them) its envs x its longest episode x ``STEP_BYTES``. Each scenario's paths
    are counted once, not once per seed, so a run of a million seeds costs nothing to size."""
    runs = [run for _, _, run in scenario_runs(scenarios, [0])]
    timestep = float(load_model().opt.timestep)
    total = 0
    for group, indices in batch_jobs(specs, runs):
        steps = [episode_steps(runs[i].scenario, group[0], timestep) for i in indices]
        total += len(group) * len(steps) * n_seeds * max(steps) * STEP_BYTES
    return total


def size_problem(
    specs: Sequence[ControllerSpec], scenarios: Sequence[Scenario], n_seeds: int, available: int | None
) -> str | None:
    """Why the run does not fit in ``available`` bytes (its logs alone exceed them), or None."""
    need = log_bytes(specs, scenarios, n_seeds)
    if available is None or need <= available:
        return None
    return (
        f"{n_seeds} seeds of {len(scenarios)} scenario(s) and {len(specs)} controller(s) log at least "
        f"{_gib(need)} GiB of episode data, more than the {_gib(available)} GiB of memory available: "
        "use fewer seeds, scenarios or controllers"
    )


def _gib(n: int) -> str:
    return f"{n / 2**30:.3g}"
