"""MPCController across calls and episodes: the alpha error wrapped, each solve warm-started from
the last plan shifted by one step, a failed solve's OSC fallback with the observer's estimate
cancelled, and ``reset(env_ids)`` restarting only those envs (their plan, last torque, counts)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from stubs import Fixed

from controllers import (
    CONFIG_DIR,
    MPCController,
    ObserverOSC,
    OSCObserverConfig,
    load_controller_config,
    make_controller,
)
from controllers.qp import QPSolver
from puma_env import kinematics

SHIPPED = load_controller_config(CONFIG_DIR / "mpc.yaml")
CAPPED = dataclasses.replace(SHIPPED, solver="osqp", max_iterations=1, tolerance=1e-12)  # every solve fails
POSE = (0.6, 0.35, 0.0)
Q = kinematics.inverse(np.array(POSE)) + 1e-3


def test_a_tip_a_whole_turn_off_in_alpha_poses_the_same_qp():
    ctrl = make_controller("mpc")
    ctrl.reset(Fixed(POSE))
    x, v = kinematics.forward(Q), np.array([0.01, -0.02, 0.03])
    b, c = np.diag([10.0, 5.0, 1.0]), np.array([1.0, -2.0, 0.5])
    p, g, *_ = ctrl.problem(0, 0.0, x, v, b, c)
    p_turned, g_turned, *_ = ctrl.problem(0, 0.0, x + np.array([0.0, 0.0, 2 * np.pi]), v, b, c)
    np.testing.assert_array_equal(p_turned, p)
    np.testing.assert_allclose(g_turned, g, rtol=1e-9, atol=1e-9 * np.abs(g).max())


def _recorded_starts(ctrl: MPCController, env: int = 0) -> list:
    """The warm start each later solve of env ``env`` is given (the solver itself still solves)."""
    starts, solver = [], ctrl._solvers[env]
    solve = solver.solve
    solver.solve = lambda *args: starts.append(args[5]) or solve(*args)
    return starts


def test_each_solve_starts_from_the_last_plan_and_multipliers_shifted_by_one_step():
    ctrl = make_controller("mpc")
    ctrl.reset(Fixed(POSE))
    starts = _recorded_starts(ctrl)
    ctrl(0.0, Q, np.zeros(3))
    assert starts == [None]  # the first solve of an episode starts cold
    plan, duals = ctrl.plans[0].copy(), ctrl._duals[0].copy()
    ctrl(0.01, Q, np.zeros(3))
    u, y = starts[1]
    np.testing.assert_array_equal(u.reshape(-1, 3), np.concatenate([plan[1:], plan[-1:]]))
    np.testing.assert_array_equal(y, np.concatenate([duals[3:], duals[-3:]]))


def test_without_warm_start_every_solve_starts_cold():
    ctrl = MPCController(dataclasses.replace(SHIPPED, warm_start=False))
    ctrl.reset(Fixed(POSE))
    starts = _recorded_starts(ctrl)
    for k in range(3):
        ctrl(0.01 * k, Q, np.zeros(3))
    assert starts == [None, None, None]


def test_with_every_solve_failing_the_mpc_commands_the_observer_osc_torque():
    """No plan to fall back on: the OSC's torque less the observer's estimate, which grows here
    (the states do not follow the torques), as the observer OSC of the same config commands."""
    observer = OSCObserverConfig(**{f.name: getattr(CAPPED, f.name) for f in dataclasses.fields(OSCObserverConfig)})
    mpc, osc = MPCController(CAPPED), ObserverOSC(observer)  # the MPC's own observer OSC settings
    for ctrl in (mpc, osc):
        ctrl.reset(Fixed(POSE))
    dq = np.array([0.02, -0.01, 0.03])
    for k in range(4):
        tau = mpc(0.01 * k, Q + 1e-3 * k, dq * (1 + k))
        np.testing.assert_allclose(tau, osc(0.01 * k, Q + 1e-3 * k, dq * (1 + k)), rtol=1e-9, atol=1e-9)
        assert mpc.fallback
    assert np.abs(mpc.disturbance_estimate).max() > 1.0  # the estimate was there to cancel


def test_resetting_one_env_leaves_the_other_envs_plan_and_last_torque():
    """Env 0 of a batch goes on as it would alone after env 1 restarts; env 1 restarts as a fresh
    controller does."""
    paths = [Fixed(POSE), Fixed((POSE[0] + 0.02, POSE[1] - 0.01, POSE[2]))]
    q = np.array([Q, kinematics.inverse(np.array(paths[1].pose)) - 1e-3])
    batch, alone = make_controller("mpc"), make_controller("mpc")
    batch.reset(paths)
    alone.reset(paths[0])
    for k in range(3):
        np.testing.assert_array_equal(batch(0.01 * k, q, np.zeros((2, 3)))[0], alone(0.01 * k, q[0], np.zeros(3)))
    batch.reset(paths[1], env_ids=[1])
    fresh = make_controller("mpc")
    fresh.reset(paths[1])
    together = batch(np.array([0.03, 0.0]), q, np.zeros((2, 3)))
    np.testing.assert_array_equal(together[0], alone(0.03, q[0], np.zeros(3)))
    np.testing.assert_array_equal(together[1], fresh(0.0, q[1], np.zeros(3)))


def test_resetting_one_env_zeroes_its_fallback_count_and_flag_only():
    ctrl = MPCController(CAPPED)
    ctrl.reset([Fixed(POSE), Fixed(POSE)])
    q = np.tile(Q, (2, 1))
    for k in range(2):
        ctrl(0.01 * k, q, np.zeros((2, 3)))
    assert ctrl.fallback_count.tolist() == [2, 2] and ctrl.fallback.tolist() == [True, True]
    ctrl.reset(Fixed(POSE), env_ids=[0])
    assert ctrl.fallback_count.tolist() == [0, 2] and ctrl.fallback.tolist() == [False, True]


def test_a_vector_envs_unreported_autoreset_restarts_the_fallback_count():
    # Before: the plan was dropped at the new episode's t = 0, but the count went on from the last one.
    ctrl = MPCController(CAPPED)  # every solve hits its iteration cap: every call is a fallback
    ctrl.reset(Fixed(POSE))
    for k in range(3):
        ctrl(0.01 * k, Q, np.zeros(3))
    assert ctrl.fallback_count.tolist() == [3]
    ctrl(0.0, Q, np.zeros(3))  # t back at 0: the env started a new episode without a reset here
    assert ctrl.fallback_count.tolist() == [1] and ctrl.fallback


def test_a_trackers_tip_is_where_the_plan_starts():
    ctrl = make_controller("mpc")
    ctrl.reset(Fixed(POSE))
    seen, problem = [], ctrl.problem
    ctrl.problem = lambda env, t, x, v, b, c: seen.append((x.copy(), v.copy())) or problem(env, t, x, v, b, c)
    tip, rate = kinematics.forward(Q) + np.array([0.003, -0.002, 0.01]), np.array([0.01, 0.02, -0.03])
    ctrl(0.0, Q, np.zeros(3), tip_pose=tip, tip_velocity=rate)
    np.testing.assert_array_equal(seen[0][0], tip)
    np.testing.assert_array_equal(seen[0][1], rate)


@pytest.mark.parametrize("solver", ["proxsuite", "osqp"])
def test_a_qp_warm_started_at_its_solution_takes_fewer_iterations_than_cold(solver):
    ctrl = make_controller("mpc")
    ctrl.reset(Fixed(POSE))
    b, c = np.diag([10.0, 5.0, 1.0]), np.array([1.0, -2.0, 0.5])
    problem = ctrl.problem(0, 0.0, kinematics.forward(Q), np.zeros(3), b, c)
    n = 3 * ctrl.config.horizon
    cold = QPSolver(solver, n, n, 1e-9, 20000).solve(*problem)
    warm = QPSolver(solver, n, n, 1e-9, 20000).solve(*problem, (cold.u, cold.y))
    assert cold.solved and warm.solved
    assert warm.iterations < cold.iterations


def test_the_torque_rate_term_holds_the_next_torque_near_the_one_last_commanded():
    """A heavy torque-rate weight: the second call's torque stays by the first's (about 48 Nm on
    joint 1 to hold the arm up), not by zero."""
    ctrl = MPCController(dataclasses.replace(SHIPPED, torque_rate_weight=(1e4, 1e4, 1e4)))
    ctrl.reset(Fixed(POSE))
    first = ctrl(0.0, Q, np.zeros(3))
    assert np.abs(first).max() > 40.0
    np.testing.assert_allclose(ctrl(0.01, Q, np.zeros(3)), first, atol=1.0)
