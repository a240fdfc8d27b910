"""MPCController: the plan within the limits, the unconstrained limit (a discrete LQR computed here),
warm start, a copy, the counted fallback, bad configs."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import gymnasium as gym
import numpy as np
import pytest
from messages import exactly
from scipy.linalg import solve_discrete_are
from stubs import Fixed

import puma_env
from controllers import (
    CONFIG_DIR,
    MPCController,
    load_controller_config,
    make_controller,
    torques_to_action,
)
from controllers.qp import QPResult, QPSolver
from puma_env import kinematics
from train.evaluation.split import SplitController
from train.evaluation.user_controllers import CheckedController

SHIPPED = load_controller_config(CONFIG_DIR / "mpc.yaml")
POSE = (0.6, 0.35, 0.0)


def c1_states(controller, steps: int):
    """Drive ``controller`` on C1 (full speed at t = 0: joint 1 at its limit) for ``steps`` steps;
    yields after every call."""
    env = gym.make(puma_env.ENV_ID, trajectory="circle")
    _, info = env.reset(seed=0)
    controller.reset(env.unwrapped.trajectory)
    try:
        for _ in range(steps):
            tau = controller(info["time"], info["q"], info["dq"])
            yield info, tau
            _, _, _, _, info = env.step(torques_to_action(tau, env.unwrapped.torque_limits))
    finally:
        env.close()


def test_the_plan_is_within_the_torque_limits_at_every_step():
    ctrl = make_controller("mpc")
    limit = (1.0 - ctrl.config.torque_margin) * ctrl.torque_limits
    tolerance = 1e-6 * ctrl.torque_limits
    at_limit = 0
    for _, tau in c1_states(ctrl, 15):
        assert not ctrl.fallback
        assert np.all(np.abs(ctrl.plan_torques[0]) <= limit + tolerance)  # every step of the horizon
        assert np.all(np.abs(tau) <= limit) and not ctrl.saturated.any()
        at_limit += bool(np.any(np.abs(ctrl.plan_torques[0]) > limit - 1e-3))
    assert at_limit >= 3  # the constraints were active: C1's start needs joint 1's whole torque


def test_with_the_limits_far_away_the_first_torque_is_the_discrete_lqr_law():
    """A long horizon without active constraints and no torque-rate term: a_0 -> -K z of the
    infinite-horizon LQR of the double integrator per axis, tau = B a_0 + c."""
    config = dataclasses.replace(SHIPPED, horizon=100, torque_rate_weight=(0.0, 0.0, 0.0), tolerance=1e-10)
    ctrl = MPCController(config)
    ctrl.torque_limits = 1e6 * ctrl.torque_limits
    ctrl.reset(Fixed(POSE))
    q = kinematics.inverse(np.array(POSE)) + np.array([2e-3, -1e-3, 1e-3])
    dq = np.array([0.01, -0.02, 0.03])
    tau = ctrl(0.0, q, dq)
    h = config.step
    a_matrix, b_vector = np.array([[1.0, h], [0.0, 1.0]]), np.array([[0.5 * h * h], [h]])
    x, jac = kinematics.forward(q), kinematics.jacobian(q)
    z = np.stack([x - np.array(POSE), jac @ dq])  # (2, 3): pose and velocity error per axis
    accel = np.empty(3)
    for axis in range(3):
        q_cost = np.diag([config.position_weight[axis], config.velocity_weight[axis]])
        r_cost = np.array([[config.acceleration_weight[axis]]])
        p = solve_discrete_are(a_matrix, b_vector, q_cost, r_cost)
        gain = np.linalg.solve(r_cost + b_vector.T @ p @ b_vector, b_vector.T @ p @ a_matrix)
        accel[axis] = -(gain @ z[:, axis])[0]
    mass, bias = ctrl.nominal.dynamics(q, dq)
    jdot_dq = kinematics.jacobian_dot(q, dq) @ dq
    reference = mass @ np.linalg.solve(jac, accel - jdot_dq) + bias + ctrl.nominal.friction(dq)
    np.testing.assert_allclose(tau, reference, rtol=1e-4, atol=1e-6 * np.abs(reference).max())


@pytest.mark.parametrize("solver", ["proxsuite", "osqp"])
def test_warm_start_changes_the_solution_by_no_more_than_the_tolerance(solver):
    config = dataclasses.replace(SHIPPED, solver=solver, max_iterations=20000)
    ctrl = MPCController(config)
    states = c1_states(ctrl, 6)
    for _ in states:
        pass
    env_state = ctrl.plans[0].reshape(-1)  # the last plan: the warm start of the next solve
    q, dq = kinematics.inverse(np.array(POSE)), np.zeros(3)
    mass, bias = ctrl.nominal.dynamics(q, dq)
    x, jac = kinematics.forward(q), kinematics.jacobian(q)
    b = jac.T @ ctrl._task_inertia(jac[None], mass[None])[0]
    problem = ctrl.problem(0, 0.05, x, jac @ dq, b, bias)
    n = 3 * config.horizon
    cold = QPSolver(solver, n, n, config.tolerance, config.max_iterations).solve(*problem)
    warm = QPSolver(solver, n, n, config.tolerance, config.max_iterations).solve(*problem, (env_state, np.zeros(n)))
    assert cold.solved and warm.solved
    scale = max(1.0, float(np.abs(cold.u).max()))
    assert np.abs(warm.u - cold.u).max() <= config.tolerance * scale * 10


@pytest.mark.parametrize("solver", ["proxsuite", "osqp"])
@pytest.mark.parametrize("copied", [copy.deepcopy, lambda c: pickle.loads(pickle.dumps(c))], ids=["deepcopy", "pickle"])
def test_a_copy_of_a_used_mpc_plans_as_the_original(solver, copied):
    """The solvers' own objects do not survive a copy (a copied ProxSuite QP crashed the process
    on its next update): a copy builds its own, warm-started from the original's last plan, and
    plans as the original does on the next states, to the solver's tolerance (as the warm start
    changes a solution: ``test_warm_start_changes_the_solution_by_no_more_than_the_tolerance``)."""
    ctrl = MPCController(dataclasses.replace(SHIPPED, solver=solver))
    twin = None
    for k, (info, tau) in enumerate(c1_states(ctrl, 6)):
        if k == 2:
            twin = copied(ctrl)
        elif twin is not None:
            limit = SHIPPED.tolerance * float(np.abs(tau).max()) * 10
            np.testing.assert_allclose(twin(info["time"], info["q"], info["dq"]), tau, atol=limit)
            assert not twin.fallback
    assert twin is not None


def test_a_failed_solve_falls_back_to_the_last_plan_then_the_osc_and_is_counted():
    ctrl = make_controller("mpc")
    ctrl.reset(Fixed(POSE))
    q = kinematics.inverse(np.array(POSE)) + 1e-3
    dq = np.zeros(3)
    first = ctrl(0.0, q, dq)
    assert not ctrl.fallback and ctrl.fallback_count[0] == 0
    planned = ctrl.plan_torques[0].copy()
    failed = QPResult(np.full(3 * ctrl.config.horizon, np.nan), np.zeros(3 * ctrl.config.horizon), False, 1)
    ctrl._solvers[0].solve = lambda *args, **kwargs: failed  # every later solve fails
    second = ctrl(0.0, q, dq)  # the same time and state: the same model terms
    assert ctrl.fallback and ctrl.fallback_count[0] == 1
    np.testing.assert_allclose(second, planned[1], rtol=1e-9, atol=1e-9)
    assert not np.allclose(second, first)
    for k in range(2, ctrl.config.horizon):  # every later step of the plan, to its last
        np.testing.assert_allclose(ctrl(0.0, q, dq), planned[k], rtol=1e-9, atol=1e-9)
    osc = make_controller("osc_observer")
    osc.reset(Fixed(POSE))
    osc(0.0, q, dq)
    np.testing.assert_allclose(ctrl(0.0, q, dq), osc(0.0, q, dq), rtol=1e-9, atol=1e-9)  # no plan step left
    assert ctrl.fallback_count[0] == ctrl.config.horizon


def test_fallback_reads_false_before_the_first_call_as_saturated_does():
    mpc = make_controller("mpc")
    assert mpc.fallback == np.False_ and mpc.saturated.tolist() == [False, False, False]
    # A user's factory may return the built-in MPC: its checks read the attribute before any reset.
    assert CheckedController("mine:mpc", mpc).fallback.shape == (0,)


def test_the_iteration_cap_falls_back_without_nan_and_puma_eval_counts_it():
    ctrl = MPCController(dataclasses.replace(SHIPPED, solver="osqp", max_iterations=1, tolerance=1e-12))
    split = SplitController([ctrl, make_controller("osc")], [[0], [1]])
    split.reset([Fixed(POSE), Fixed(POSE)])
    q = np.tile(kinematics.inverse(np.array(POSE)) + 1e-3, (2, 1))
    for k in range(3):
        tau = split(np.full(2, 0.01 * k), q, np.zeros((2, 3)))
        assert np.isfinite(tau).all()
        assert split.fallback.tolist() == [True, False]
    assert ctrl.fallback_count.tolist() == [3]


@pytest.mark.parametrize("cap", [5, 10, 20, 200])
def test_a_proxsuite_solve_counts_as_solved_only_within_the_cap_of_its_iterations(cap):
    # A cold solve far from the path: it counted 34 inner iterations as solved under a cap of 10.
    from puma_env.trajectories import preset

    ctrl = MPCController(dataclasses.replace(SHIPPED, solver="proxsuite", max_iterations=cap))
    ctrl.reset(preset("circle"))
    ctrl(0.0, np.array([0.3, 0.9, -0.5]), np.zeros(3))
    iterations = int(np.asarray(ctrl.iterations).reshape(-1)[0])  # 29-34 here
    assert bool(np.asarray(ctrl.fallback).reshape(-1)[0]) == (iterations > cap), (cap, iterations)
    assert (iterations > cap) == (cap < 30)  # the cases above and below the cap both occur


def test_the_osc_fallback_of_one_env_uses_that_envs_gains_and_tip():
    """Every solve capped at one iteration falls back to the OSC: env 1 of a batch with its own gains
    and a tracker's tip gets the torque it gets alone."""
    capped = dataclasses.replace(SHIPPED, solver="osqp", max_iterations=1, tolerance=1e-12)
    paths = [Fixed(POSE), Fixed((POSE[0] + 0.02, POSE[1] - 0.01, POSE[2]))]
    kp, kv = [[2500.0, 1500.0, 400.0], [100.0, 100.0, 100.0]], [[100.0, 100.0, 40.0], [20.0, 20.0, 20.0]]
    q = np.array([kinematics.inverse(np.array(path.pose)) + 1e-3 for path in paths])
    dq = np.array([[0.01, -0.02, 0.03], [-0.02, 0.01, 0.0]])
    tip = kinematics.forward(q) + np.array([[0.0, 0.0, 0.0], [0.003, -0.002, 0.0]])
    batch = MPCController(capped)
    batch.reset(paths)
    batch.set_env_gains(kp, kv)
    together = batch(0.0, q, dq, tip_pose=tip, tip_velocity=np.zeros((2, 3)))
    assert batch.fallback.tolist() == [True, True]
    for env, path in enumerate(paths):
        alone = MPCController(dataclasses.replace(capped, kp=kp[env], kv=kv[env]))
        alone.reset(path)
        torque = alone(0.0, q[env], dq[env], tip_pose=tip[env], tip_velocity=np.zeros(3))
        np.testing.assert_allclose(together[env], torque, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"horizon": 0}, "horizon must be a whole number >= 1, got 0"),
        (
            {"horizon": 10**12},
            "horizon must be a whole number <= 100 [steps] (MAX_HORIZON: a longer plan is not solved within a "
            "10 ms control step), got 1000000000000",
        ),
        (
            {"horizon": 101},
            "horizon must be a whole number <= 100 [steps] (MAX_HORIZON: a longer plan is not solved within a "
            "10 ms control step), got 101",
        ),
        (
            {"position_weight": [1.0, -2.0, 1.0]},
            "position_weight must be a list of 3 finite numbers >= 0 [1/s^4]; negative weight -2.0 in [1.0, -2.0, 1.0]",
        ),
        (
            {"torque_rate_weight": [0.0, 0.0, -1e-3]},
            "torque_rate_weight must be a list of 3 finite numbers >= 0 [(m/s^2)^2/Nm^2]; "
            "negative weight -0.001 in [0.0, 0.0, -0.001]",
        ),
        ({"torque_margin": 0.7}, "torque_margin must be a number in [0, 0.5) (a fraction of the limits), got 0.7"),
        ({"torque_margin": 0.5}, "torque_margin must be a number in [0, 0.5) (a fraction of the limits), got 0.5"),
        ({"solver": "cvxopt"}, "solver must be one of ['osqp', 'proxsuite'], got 'cvxopt'"),
        ({"warm_start": "yes"}, "warm_start must be true or false, got 'yes'"),
        ({"max_iterations": 0}, "max_iterations must be a whole number >= 1, got 0"),
        (
            {"position_weight": [0, 1, 1], "velocity_weight": [0, 1, 1], "acceleration_weight": [0, 1, 1]},
            "each task axis needs a position, velocity or acceleration weight > 0 (else the cost does not "
            "determine its plan), got position_weight=(0.0, 1.0, 1.0), velocity_weight=(0.0, 1.0, 1.0), "
            "acceleration_weight=(0.0, 1.0, 1.0)",
        ),
    ],
)
def test_bad_configs_name_the_value(changes, message):
    with pytest.raises(ValueError, match=exactly(f"controller config: {message}")):
        load_controller_config({"type": "mpc", **changes})


def test_the_default_run_plays_the_mpc_on_c4_and_c1_only_and_counts_its_fallbacks():
    from train.evaluation.batches import evaluate
    from train.evaluation.scenarios import Scenario, get_scenarios
    from train.evaluation.selection import select_controllers
    from train.evaluation.specs import ControllerSpec

    default, _ = select_controllers(None, [], [], has_sb3=False)
    assert {s.name: s.only_scenarios for s in default}["mpc"] == ("nominal", "circle")
    chosen, _ = select_controllers(["mpc"], [], [], has_sb3=False)
    assert chosen[0].only_scenarios is None
    specs = [ControllerSpec("mpc", only_scenarios=("circle",)), ControllerSpec("osc")]
    scenarios = [
        *get_scenarios(["circle"]),
        Scenario("heavy_circle", "C1 with 0.5 kg", {"trajectory": "circle", "payload": 0.5}),
    ]
    records, logs = evaluate(specs, scenarios, [0], progress=False)
    played = [(r["controller"], r["scenario"]) for r in records]
    assert played == [("mpc", "circle"), ("osc", "circle"), ("osc", "heavy_circle")]
    assert records[0]["solver_fallbacks"] == 0 and "solver_fallbacks" not in records[1]
    assert ("mpc", "heavy_circle", 0) not in logs


def test_the_call_benchmark_writes_its_percentiles_and_targets(tmp_path, monkeypatch, capsys):
    import json

    from benchmarks import mpc_call

    monkeypatch.setattr(mpc_call, "SCENARIOS", ("circle",))
    assert mpc_call.main(["--json", str(tmp_path / "mpc.json")]) == 0
    results = json.loads((tmp_path / "mpc.json").read_text())
    assert results["mpc"]["calls"] == 500 and results["mpc"]["fallbacks"] == 0
    assert 0 < results["mpc"]["median_ms"] <= results["mpc"]["p99_ms"] <= results["mpc"]["max_ms"]
    assert set(results["targets"]) == {"median_ms", "p99_ms"}
    assert "median [ms]" in capsys.readouterr().out


def test_the_sweep_prints_a_row_per_variant(capsys):
    from benchmarks import mpc_variants

    mpc_variants.main(["--variants", "H 5", "--scenarios", "circle"])
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3 and lines[2].startswith("| H 5 | ")


def test_an_earlier_time_starts_the_env_afresh():
    """A vector env's autoreset that nobody reported: the time goes back, the last plan and torque go."""
    ctrl = make_controller("mpc")
    ctrl.reset(Fixed(POSE))
    q = kinematics.inverse(np.array(POSE)) + 1e-3
    first = ctrl(0.0, q, np.zeros(3))
    ctrl(0.01, q + 1e-3, np.zeros(3))
    again = ctrl(0.0, q, np.zeros(3))
    np.testing.assert_allclose(again, first, rtol=1e-6, atol=1e-6)


def _documented_cost(config, u, x0, v0, samples, b, c, last):
    """The MPC module doc's cost, with the double integrator stepped one h at a time (not S_x)."""
    h, horizon = config.step, config.horizon
    p_d, v_d, a_d = samples
    wp, wv, wa, wr = (
        np.array(w)
        for w in (config.position_weight, config.velocity_weight, config.acceleration_weight, config.torque_rate_weight)
    )
    x, v, cost = x0.copy(), v0.copy(), 0.0
    previous = last
    for k in range(horizon):
        a = u[k]
        cost += np.sum(wa * (a - a_d[k]) ** 2)
        tau = b @ a + c
        if previous is not None:
            cost += np.sum(wr * (tau - previous) ** 2)
        previous = tau
        x, v = x + h * v + 0.5 * h * h * a, v + h * a
        cost += np.sum(wp * (p_d[k + 1] - x) ** 2) + np.sum(wv * (v_d[k + 1] - v) ** 2)
    return cost


def test_the_mpc_qp_is_the_documented_cost_with_and_without_a_last_torque():
    """1/2 u'Pu + g'u differs from the documented cost / 2 by a constant: compare differences
    between random plans, on a moving path, on the first call (no tau_-1) and a later one."""
    from controllers import make_controller
    from puma_env.trajectories import preset

    ctrl = make_controller("mpc")
    path = preset("blended_circles")
    ctrl.reset(path)
    config, horizon = ctrl.config, ctrl.config.horizon
    rng = np.random.default_rng(0)
    t = 3.0
    q = kinematics.inverse(path.sample(t)[0]) + rng.normal(0, 1e-3, 3)
    x, jac = kinematics.forward(q), kinematics.jacobian(q)
    v = jac @ rng.normal(0, 0.05, 3)
    b, c = rng.normal(size=(3, 3)) * 10, rng.normal(size=3) * 5
    samples = path.sample(t + config.step * np.arange(horizon + 1))
    for last in (None, rng.normal(size=3) * 5):
        if last is None:
            ctrl._has_last[0] = False
        else:
            ctrl._has_last[0], ctrl._last_torque[0] = True, last
        p, g, *_ = ctrl.problem(0, t, x, v, b, c)
        u1, u2 = rng.normal(size=(2, horizon, 3))
        qp = [0.5 * u.ravel() @ p @ u.ravel() + g @ u.ravel() for u in (u1, u2)]
        cost = [_documented_cost(config, u, x, v, samples, b, c, last) for u in (u1, u2)]
        np.testing.assert_allclose(qp[0] - qp[1], 0.5 * (cost[0] - cost[1]), rtol=1e-9)
