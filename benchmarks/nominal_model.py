"""``python -m benchmarks.nominal_model``: what the controllers' nominal model and a control call
cost per batch of N envs, against the physics of one control step.

Compared, in interleaved rounds (medians; on a shared machine only the ratios within a run mean
much):

* ``numpy chain``: ``NominalModel.dynamics`` on (N, 3) states (M and the bias, the textbook planar
  chain read from the compiled model), as the controllers use it;
* ``MuJoCo per env``: the same M and bias by a Python loop of MuJoCo calls, one env after the
  other (``mj_kinematics``, ``mj_comPos``, ``mj_crb``, ``mj_fullM``, ``mj_comVel``, ``mj_rne``: the
  stages the terms need, about half an ``mj_forward``);
* ``OSC call``: one full ``OperationalSpaceController`` call on the batch;
* ``physics``: ``mujoco.rollout`` of the N plants over one 10 ms control step (10 physics steps),
  on a persistent pool with one thread per core: the cost a control call adds to.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
from mujoco import rollout

from benchmarks.timing import interleaved
from controllers import OperationalSpaceController
from controllers.nominal import NominalModel
from puma_env import kinematics
from puma_env.batch import machine_cores
from puma_env.model import load_model
from puma_env.trajectories import preset
from train.help_format import command_parser

FRAME_SKIP = 10


def _states(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """N states near C4 at spread times."""
    trajectory = preset("blended_circles")
    times = np.linspace(0.5, 19.5, n)
    poses, velocities, _ = trajectory.sample(times)
    q = kinematics.inverse(poses)
    dq = np.linalg.solve(kinematics.jacobian(q), velocities[..., None])[..., 0]
    return times, q, dq


def blocks(n: int, calls: int) -> dict[str, object]:
    model = load_model()
    nominal = NominalModel(model)
    data = mujoco.MjData(model)
    times, q, dq = _states(n)
    osc = OperationalSpaceController()
    osc.reset([preset("blended_circles")] * n)
    mass = np.zeros((3, 3))
    bias = np.zeros(3)

    def numpy_chain() -> float:
        start = time.perf_counter()
        for _ in range(calls):
            nominal.dynamics(q, dq)
        return time.perf_counter() - start

    def mujoco_per_env() -> float:
        start = time.perf_counter()
        for _ in range(calls):
            for k in range(n):
                data.qpos[:], data.qvel[:] = q[k], dq[k]
                mujoco.mj_kinematics(model, data)
                mujoco.mj_comPos(model, data)
                mujoco.mj_crb(model, data)
                mujoco.mj_fullM(model, data, mass)
                mujoco.mj_comVel(model, data)
                mujoco.mj_rne(model, data, 0, bias)
        return time.perf_counter() - start

    def osc_call() -> float:
        start = time.perf_counter()
        for _ in range(calls):
            osc(times, q, dq)
        return time.perf_counter() - start

    cores = machine_cores()  # the affinity mask: the cores this process may run on
    runner = rollout.Rollout(nthread=cores)
    state = np.zeros((n, mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    state[:, 1:4] = q
    state[:, 4:7] = dq
    control = np.zeros((n, FRAME_SKIP, model.nu))
    datas = [mujoco.MjData(model) for _ in range(cores)]

    def physics() -> float:
        start = time.perf_counter()
        for _ in range(calls):
            runner.rollout([model] * n, datas, state, control, nstep=FRAME_SKIP, skip_checks=True)
        return time.perf_counter() - start

    return {
        "numpy chain": numpy_chain,
        "MuJoCo per env": mujoco_per_env,
        "OSC call": osc_call,
        "physics (rollout, 10 steps)": physics,
    }


def main(argv: list[str] | None = None) -> None:
    parser = command_parser("python -m benchmarks.nominal_model", __doc__)
    parser.add_argument("--envs", type=int, nargs="+", default=[1, 64], help="batch sizes N (default: 1 64)")
    parser.add_argument("--calls", type=int, default=200, help="calls per timed block")
    parser.add_argument("--repeats", type=int, default=7, help="interleaved rounds (the median is shown)")
    args = parser.parse_args(argv)
    for option, values in (("--envs", args.envs), ("--calls", [args.calls]), ("--repeats", [args.repeats])):
        bad = [v for v in values if v < 1]
        if bad:
            parser.error(f"{option} must be whole numbers >= 1, got {bad[0]}")
    print("| N | " + " | ".join(blocks(1, 1)) + " |  [us per call, median]")
    print("|---:|" + "---:|" * 4)
    for n in args.envs:
        seconds = interleaved(blocks(n, args.calls), args.repeats)
        medians = [float(np.median(s)) / args.calls * 1e6 for s in seconds.values()]
        print(f"| {n} | " + " | ".join(f"{m:.0f}" for m in medians) + " |")


if __name__ == "__main__":
    main()
