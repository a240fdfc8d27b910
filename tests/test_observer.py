"""The disturbance-observer OSC: the sampled momentum observer against known disturbances, its
estimate at zero with a perfect model, torque limits, reset, batch, config."""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np
import pytest
from messages import exactly
from stubs import Fixed

from controllers import (
    CONFIG_DIR,
    MomentumObserver,
    ObserverOSC,
    OSCObserverConfig,
    load_controller_config,
    make_controller,
)
from puma_env import kinematics
from puma_env.model import load_model, torque_limits
from puma_env.trajectories import APPROACH_CONFIGURATION, preset

FRAME_SKIP = 10  # 1 ms physics, 100 Hz control
GRAVITY = 9.81  # m/s^2, the model's


def closed_loop(ctrl, trajectory, q0, plant, steps):
    """Run ``ctrl`` on ``plant`` (plain MuJoCo) from rest at q0: per step the time after the call,
    the torque, the estimate after the call and the state."""
    data = mujoco.MjData(plant)
    data.qpos[:] = q0
    mujoco.mj_forward(plant, data)
    ctrl.reset(trajectory)
    out = {"t": [], "tau": [], "estimate": [], "q": [], "saturated": []}
    for _ in range(steps):
        out["t"].append(data.time)
        tau = ctrl(data.time, data.qpos.copy(), data.qvel.copy())
        out["tau"].append(tau)
        out["estimate"].append(ctrl.disturbance_estimate)
        out["saturated"].append(ctrl.saturated.copy())
        data.ctrl[:] = tau
        mujoco.mj_step(plant, data, nstep=FRAME_SKIP)
        out["q"].append(data.qpos.copy())
    return {k: np.array(v) for k, v in out.items()}


# --- the sampled observer on its own ------------------------------------------------------------


def test_first_order_estimate_is_the_sampled_low_pass_of_a_constant_disturbance():
    """dp/dt = tau + d with tau = beta = 0: the estimate after n steps is d (1 - exp(-K n dt))."""
    d = np.array([[3.0, -1.5, 0.25]])
    gain, dt = 30.0, 0.01
    observer = MomentumObserver(1, gain)
    observer.reset(np.array([0]))
    for k in range(40):
        t = k * dt
        estimate = observer.update(np.array([t]), d * t, np.zeros((1, 3)))
        observer.record(np.zeros((1, 3)))
        np.testing.assert_allclose(estimate, d * (1.0 - math.exp(-gain * dt) ** k), rtol=1e-12, atol=1e-12)


def test_second_order_estimate_follows_a_ramp_without_lag():
    """A disturbance d(t) = a t: the first-order estimate lags by a / K, the second-order one not."""
    a, gain, dt = np.array([[2.0, -1.0, 0.5]]), 30.0, 0.01
    first, second = MomentumObserver(1, gain, 1), MomentumObserver(1, gain, 2)
    for k in range(300):
        t = np.array([k * dt])
        momentum = 0.5 * a * t[0] ** 2  # p = int d dt
        first.update(t, momentum, np.zeros((1, 3)))
        second.update(t, momentum, np.zeros((1, 3)))
    mean_of_last_step = a * (t[0] - dt / 2)  # what the momentum balance of one step measures
    assert np.abs(second.estimate - mean_of_last_step).max() < 1e-9
    lag = np.abs(first.estimate - mean_of_last_step).max()
    assert lag > 0.5 * np.abs(a).max() / gain  # of the order of a / K for the first order


@pytest.mark.parametrize("gain", [30.0, 100.0, 300.0])
def test_second_order_estimate_has_a_double_pole_at_exp_minus_k_dt(gain):
    """A constant disturbance d from the first step: the estimate's error e_k = d - r_k of a double
    pole z = exp(-K dt) obeys e_(k+2) - 2 z e_(k+1) + z^2 e_k = 0, and decays, at any gain K."""
    d, dt = np.array([[3.0, -1.5, 0.25]]), 0.01
    z = math.exp(-gain * dt)
    observer = MomentumObserver(1, gain, 2)
    errors = []
    for k in range(60):
        estimate = observer.update(np.array([k * dt]), d * k * dt, np.zeros((1, 3)))
        observer.record(np.zeros((1, 3)))
        errors.append(d - estimate)
    e = np.array(errors)
    np.testing.assert_allclose(e[2:] - 2 * z * e[1:-1] + z**2 * e[:-2], 0.0, atol=1e-12)
    assert np.abs(e[-1]).max() < 1e-6 * np.abs(d).max()


def test_observer_checks_its_arguments():
    with pytest.raises(ValueError, match=re.escape("gain must be a finite number > 0 [1/s], got 0.0")):
        MomentumObserver(1, 0.0)
    with pytest.raises(ValueError, match=re.escape("order must be 1 or 2, got 3")):
        MomentumObserver(1, 30.0, 3)


@pytest.mark.parametrize(
    ("gain", "order", "lookahead", "rule"),
    [
        (0.0, 1, 0.0, "gain must be a finite number > 0 [1/s], got 0.0"),
        (0.0, 3, -1.0, "gain must be a finite number > 0 [1/s], got 0.0"),  # the gain is checked first
        (30.0, 3, 0.0, "order must be 1 or 2, got 3"),
        (30.0, True, 0.0, "order must be 1 or 2, got True"),
        (30.0, 2, -0.01, "lookahead must be a finite number >= 0 [s], got -0.01"),
    ],
)
def test_the_observer_and_its_config_refuse_a_setting_by_one_check(gain, order, lookahead, rule):
    from controllers.config import check_observer

    with pytest.raises(ValueError, match=exactly(rule)):
        check_observer(gain, order, lookahead)
    with pytest.raises(ValueError, match=exactly(rule)):
        MomentumObserver(1, gain, order, lookahead)
    with pytest.raises(ValueError, match=exactly(f"observer_{rule}")):
        OSCObserverConfig(observer_gain=gain, observer_order=order, observer_lookahead=lookahead)


# --- the controller on the plant ----------------------------------------------------------------


def test_estimate_converges_to_a_payload_gravity_torque():
    """An unmodelled point mass m at the tool tip at rest: its gravity torque is -m g (dy_tip/dq),
    the y row of the seed's Jacobian (A3). The estimate is within 1 % of it after 0.1 s (ten
    control steps; a step of 1/K_O = 0.01 s, the rest is the arm settling back), and the
    arm holds the pose (friction off in plant and model: the payload is the only disturbance)."""
    payload = 1.0
    q_star = np.array(APPROACH_CONFIGURATION)
    expected = -payload * GRAVITY * kinematics.jacobian(q_star)[1]
    plant = load_model(payload=payload, friction_scale=0.0)
    ctrl = ObserverOSC(OSCObserverConfig(friction_compensation=False))
    run = closed_loop(ctrl, Fixed(tuple(kinematics.forward(q_star))), q_star, plant, 100)
    after = run["t"] >= 0.1 - 1e-9
    error = np.abs(run["estimate"][after] - expected).max(axis=1)
    assert error.max() <= 0.01 * np.abs(expected).max()
    assert np.abs(run["estimate"][0]).max() == 0.0  # no estimate before one step is measured
    np.testing.assert_allclose(run["q"][-1], q_star, atol=1e-8)  # 9.6e-10 rad after the 100 steps


def test_estimate_stays_zero_with_a_perfect_model_and_no_disturbance():
    """The nominal plant at rest on its set point: the law commands G(q), nothing moves, and the
    estimate stays at zero to numerical precision."""
    q_star = np.array([0.3, 0.8, -0.6])
    ctrl = make_controller("osc_observer")
    run = closed_loop(ctrl, Fixed(tuple(kinematics.forward(q_star))), q_star, load_model(), 200)
    assert np.abs(run["estimate"]).max() < 1e-12
    np.testing.assert_allclose(run["tau"][-1], ctrl.nominal.gravity(q_star), atol=1e-9)


def test_torques_never_exceed_the_limits():
    """A far set point with a 3 kg unmodelled payload: the law saturates, the returned torque never
    leaves the limits, and the observer (fed the clipped torque) stays finite."""
    far = Fixed(tuple(kinematics.forward(np.array([0.8, -0.5, 1.2]))))
    run = closed_loop(make_controller("osc_observer"), far, np.zeros(3), load_model(payload=3.0), 150)
    limits = torque_limits()
    assert np.all(np.abs(run["tau"]) <= limits)
    assert run["saturated"].any()
    saturated = run["saturated"]
    np.testing.assert_array_equal(np.abs(run["tau"][saturated]), np.broadcast_to(limits, saturated.shape)[saturated])
    assert np.all(np.isfinite(run["estimate"]))


# --- batch and reset ----------------------------------------------------------------------------


def test_batch_equals_single_envs_and_reset_clears_the_estimate():
    circles = preset("blended_circles")
    rng = np.random.default_rng(3)
    q0 = kinematics.inverse(circles.sample(0.0)[0])
    qs = q0 + rng.normal(0.0, 1e-3, (30, 2, 3))
    dqs = rng.normal(0.0, 0.05, (30, 2, 3))
    batch = make_controller("osc_observer")
    batch.reset([circles, circles])
    singles = [make_controller("osc_observer"), make_controller("osc_observer")]
    for single in singles:
        single.reset(circles)
    for k in range(30):
        tau = batch(k * 0.01, qs[k], dqs[k])
        for env, single in enumerate(singles):
            np.testing.assert_allclose(tau[env], single(k * 0.01, qs[k, env], dqs[k, env]), rtol=1e-12, atol=1e-9)
    estimate = batch.disturbance_estimate
    assert np.abs(estimate).min(axis=1).max() > 0.0
    batch.reset(circles, env_ids=[1])
    np.testing.assert_array_equal(batch.disturbance_estimate[0], estimate[0])
    np.testing.assert_array_equal(batch.disturbance_estimate[1], np.zeros(3))
    batch(np.array([0.30, 0.0]), qs[0], dqs[0])  # env 0 goes on, env 1 restarts at t = 0
    np.testing.assert_array_equal(batch.disturbance_estimate[1], np.zeros(3))  # one sample: no estimate yet
    batch.reset([circles, circles])
    np.testing.assert_array_equal(batch.disturbance_estimate, np.zeros((2, 3)))


def test_time_going_back_restarts_the_estimate():
    """A vector env's autoreset that nobody reported: the env's time jumps back, and its estimate
    starts afresh instead of differencing two episodes' momenta."""
    ctrl = make_controller("osc_observer")
    circles = preset("blended_circles")
    ctrl.reset([circles, circles])
    q0 = np.tile(kinematics.inverse(circles.sample(0.0)[0]), (2, 1))
    for k in range(5):
        ctrl(k * 0.01, q0, np.full((2, 3), 0.01 * k))
    assert np.all(np.abs(ctrl.disturbance_estimate) > 0)
    ctrl(np.array([0.05, 0.0]), q0, np.zeros((2, 3)))
    np.testing.assert_array_equal(ctrl.disturbance_estimate[1], np.zeros(3))
    assert np.all(np.abs(ctrl.disturbance_estimate[0]) > 0)


# --- config -------------------------------------------------------------------------------------


def test_shipped_config_and_errors():
    config = load_controller_config(CONFIG_DIR / "osc_observer.yaml")
    assert config == OSCObserverConfig()
    assert config.friction_compensation and config.observer_gain == 100.0 and config.kv == (100.0, 100.0, 40.0)
    assert type(make_controller("osc_observer")) is ObserverOSC
    with pytest.raises(ValueError, match=re.escape("observer_order must be 1 or 2, got 3")):
        load_controller_config({"type": "osc_observer", "observer_order": 3})
    with pytest.raises(ValueError, match=re.escape("observer_gain must be a finite number > 0 [1/s], got -1")):
        load_controller_config({"type": "osc_observer", "observer_gain": -1})
    with pytest.raises(ValueError, match=re.escape("observer_lookahead must be a finite number >= 0 [s], got -0.01")):
        load_controller_config({"type": "osc_observer", "observer_lookahead": -0.01})


def test_the_variant_table_names_the_shipped_controllers():
    """``python -m benchmarks.observer_variants``: its reference rows are the shipped configs."""
    from benchmarks.observer_variants import VARIANTS, controller

    def build(name):
        return controller(*VARIANTS[name])

    assert build("osc (seed gains)").config == make_controller("osc").config
    assert build("osc_friction (seed gains)").config == make_controller("osc_friction").config
    assert build("shipped: K 100 + friction model, kv_x 100").config == make_controller("osc_observer").config
    first_try = build("first try: K 30, seed gains").config
    assert (
        first_try.observer_gain == 30.0 and not first_try.friction_compensation and first_try.kv == (20.0, 100.0, 40.0)
    )


def test_first_order_observer_is_exact_for_a_linear_beta():
    """No disturbance, tau = 0, beta(t) = b t and p = int beta dt = b t^2 / 2: the trapezoid over a
    step is exact, so the estimate stays zero (a rectangle rule would read -b h / 2)."""
    b = np.array([[4.0, -2.0, 1.0]])
    dt = 0.01
    observer = MomentumObserver(1, 30.0)
    for k in range(20):
        t = k * dt
        estimate = observer.update(np.array([t]), 0.5 * b * t * t, b * t)
        observer.record(np.zeros((1, 3)))
        np.testing.assert_allclose(estimate, 0.0, atol=1e-12)


def test_second_order_step_response_is_the_double_poles():
    """A disturbance step d: the estimate follows d (1 - e^-Kt + K t e^-Kt), the step response of
    (2 K s + K^2) / (s + K)^2 (a double pole at -K_O); at K h = 0.003 Euler is 6e-3 d off it."""
    gain, dt = 30.0, 1e-4
    observer = MomentumObserver(1, gain, 2)
    d = np.array([[1.0, 2.0, -1.0]])
    worst = 0.0
    for k in range(2000):
        t = k * dt
        estimate = observer.update(np.array([t]), d * t, np.zeros((1, 3)))
        observer.record(np.zeros((1, 3)))
        if k:
            s = gain * (t - dt)
            worst = max(worst, np.abs(estimate - d * (1 - math.exp(-s) + s * math.exp(-s))).max())
    assert worst < 0.06  # 10x the 6e-3 Euler error; a 3 K (1.5 K) first gain is 0.14 (0.09) off


def test_a_one_step_lookahead_returns_the_ramps_mean_over_the_next_step():
    """d(t) = a t: the second-order estimate is the last step's mean a (t - h/2); extrapolated by
    h it is the mean over the step the torque is held for, a (t + h/2)."""
    a, gain, dt = np.array([[2.0, -1.0, 0.5]]), 30.0, 0.01
    observer = MomentumObserver(1, gain, 2, lookahead=dt)
    for k in range(300):
        t = k * dt
        returned = observer.update(np.array([t]), 0.5 * a * t**2, np.zeros((1, 3)))
    np.testing.assert_allclose(returned, a * (t + dt / 2), rtol=0, atol=1e-9)


def test_after_a_reset_the_next_sample_is_a_first_one_whatever_its_time():
    """A new episode whose clock goes on (a later t): no step is measured from the forgotten sample."""
    observer = MomentumObserver(1, gain=50.0)
    for k, momentum in enumerate((0.0, 1.0)):
        observer.update(np.array([0.01 * k]), np.full((1, 3), momentum), np.zeros((1, 3)))
    assert np.abs(observer.estimate).max() > 0.0
    observer.reset(np.array([0]))
    np.testing.assert_array_equal(observer.update(np.array([0.02]), np.full((1, 3), 5.0), np.zeros((1, 3))), 0.0)


def test_with_friction_compensation_the_observers_model_has_the_nominal_friction():
    """Two samples: the estimate is g y of the module doc's momentum balance with
    beta = C^T dq - G - f(dq), so friction the model has is not estimated as a disturbance."""
    ctrl = make_controller("osc_observer")
    assert ctrl.config.friction_compensation
    q0 = kinematics.inverse(np.array([0.6, 0.35, 0.0]))
    ctrl.reset(Fixed(tuple(kinematics.forward(q0))))
    states = [(q0, np.array([0.5, -0.4, 0.6])), (q0 + 0.005, np.array([0.45, -0.35, 0.5]))]
    nominal, h, smoothing = ctrl.nominal, 0.01, ctrl.config.friction_smoothing
    tau0 = ctrl(0.0, *states[0])
    ctrl(h, *states[1])
    momentum, beta = [], []
    for q, dq in states:
        mass, bias = nominal.dynamics(q, dq)
        momentum.append(mass @ dq)
        beta.append(nominal.mass_matrix_rate(q, dq) @ dq - bias - nominal.friction(dq, smoothing))
    mean = (momentum[1] - momentum[0]) / h - tau0 - 0.5 * (beta[0] + beta[1])
    expected = (1.0 - np.exp(-ctrl.config.observer_gain * h)) * mean
    np.testing.assert_allclose(ctrl.disturbance_estimate, expected, rtol=1e-9, atol=1e-9)
