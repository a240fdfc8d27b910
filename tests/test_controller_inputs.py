"""The controllers' refusals of bad arguments: every one a ValueError naming the bad value and what
was expected (never numpy's own message or a TypeError), and the empty restart a no-op."""

from __future__ import annotations

import numpy as np
import pytest
from messages import exactly

from controllers import (
    MomentumObserver,
    NominalModel,
    OperationalSpaceController,
    OSCConfig,
    OSCObserverConfig,
    load_controller_config,
    make_controller,
    torques_to_action,
)
from puma_env.model import torque_limits
from puma_env.trajectories import preset

Q = np.array([0.096, 0.967, -1.061])  # the lab's approach configuration


@pytest.fixture(scope="module")
def circle():
    return preset("circle")


@pytest.mark.parametrize("given", [None, 5, 2.5])
def test_reset_refuses_what_is_neither_a_trajectory_nor_a_sequence_of_them(given):
    with pytest.raises(ValueError, match=exactly(
        f"OperationalSpaceController.reset takes a trajectory or a sequence of them, got {given!r}"
    )):  # fmt: skip
        OperationalSpaceController().reset(given)


def test_an_empty_env_ids_restarts_no_env(circle):
    ctrl = OperationalSpaceController()
    ctrl.reset([circle, circle])
    before = ctrl(0.0, np.tile(Q, (2, 1)), np.zeros((2, 3)))
    ctrl.reset([], env_ids=[])  # as a vector env's loop passes the envs that ended: none this step
    ctrl.reset(circle, env_ids=[])
    assert ctrl.trajectories == (circle, circle)
    np.testing.assert_array_equal(ctrl(0.0, np.tile(Q, (2, 1)), np.zeros((2, 3))), before)


@pytest.mark.parametrize(
    ("q", "dq", "t", "message"),
    [
        ("abc", np.zeros(3), 0.0, "q must be real numbers, got 'abc'"),
        (np.array([1j, 0.0, 0.0]), np.zeros(3), 0.0, "q must be real numbers, got array([0.+1.j, 0.+0.j, 0.+0.j])"),
        (Q, ["a", "b", "c"], 0.0, "dq must be real numbers, got ['a', 'b', 'c']"),
        (Q, np.zeros(3), "0.5", "t must be real numbers, got '0.5'"),
    ],
)
def test_a_call_refuses_strings_and_complex_numbers(circle, q, dq, t, message):
    ctrl = OperationalSpaceController()
    ctrl.reset(circle)
    with pytest.raises(ValueError, match=exactly(message)):
        ctrl(t, q, dq)


def test_the_nominal_model_must_be_one():
    with pytest.raises(ValueError, match=exactly("nominal must be a NominalModel or None, got 'seed'")):
        OperationalSpaceController(OSCConfig(), nominal="seed")  # type: ignore[arg-type]


@pytest.mark.parametrize("given", [5, None])
def test_load_controller_config_refuses_what_is_neither_a_path_nor_a_mapping(given):
    with pytest.raises(ValueError, match=exactly(
        f"a controller config is a YAML file path or a mapping, got {given!r}"
    )):  # fmt: skip
        load_controller_config(given)  # type: ignore[arg-type]


def test_make_controller_refuses_a_config_dir_that_is_no_path():
    with pytest.raises(ValueError, match=exactly("config_dir must be a directory path or None, got 5")):
        make_controller("osc", config_dir=5)  # type: ignore[arg-type]


@pytest.mark.parametrize("order", [2.0, 1.5, "2"])
def test_observer_order_is_a_whole_1_or_2(order):
    with pytest.raises(ValueError, match=exactly(f"observer_order must be 1 or 2, got {order!r}")):
        OSCObserverConfig(observer_order=order)  # type: ignore[arg-type]
    config = OSCObserverConfig(observer_order=np.int64(2))  # type: ignore[arg-type]
    assert type(config.observer_order) is int and config.observer_order == 2


@pytest.mark.parametrize(
    ("tau", "limits", "message"),
    [
        ("abc", None, "tau must be 3 finite torques [Nm], got 'abc'"),
        ([1j, 0.0, 0.0], None, "tau must be 3 finite torques [Nm], got [1j, 0.0, 0.0]"),
        (np.zeros(3), "abc", "torque_limits must be 3 finite limits > 0 [Nm], got 'abc'"),
        (np.zeros(3), [1j, 1.0, 1.0], "torque_limits must be 3 finite limits > 0 [Nm], got [1j, 1.0, 1.0]"),
    ],
)
def test_torques_to_action_refuses_strings_and_complex_numbers(tau, limits, message):
    with pytest.raises(ValueError, match=exactly(message)):
        torques_to_action(tau, torque_limits() if limits is None else limits)


def test_set_env_gains_refuses_what_has_no_rows():
    with pytest.raises(ValueError, match=exactly("kp and kv must hold one row of 3 gains per env, got kp=5, kv=5")):
        OperationalSpaceController().set_env_gains(5, 5)  # type: ignore[arg-type]


def test_the_nominal_model_and_observer_refuse_bad_arguments_by_name():
    with pytest.raises(ValueError, match=exactly(
        "model must be a mujoco.MjModel or None (puma_env.robot_model.load_robot_model builds one by name), got 'seed'"
    )):  # fmt: skip
        NominalModel("seed")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=exactly("q must be finite with shape (3,) or (N, 3) [rad], got 'abc'")):
        NominalModel().mass_matrix("abc")  # type: ignore[arg-type]
    for num_envs in (-1, 2.5):
        with pytest.raises(ValueError, match=exactly(f"num_envs must be a whole number >= 0, got {num_envs!r}")):
            MomentumObserver(num_envs, 100.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=exactly("order must be 1 or 2, got 2.0")):
        MomentumObserver(1, 100.0, order=2.0)  # type: ignore[arg-type]


def test_a_tip_measurement_must_have_q_s_shape_not_only_its_size(circle):
    ctrl = OperationalSpaceController()
    ctrl.reset([circle] * 4)
    q, tip = np.tile(Q, (4, 1)), np.zeros((2, 2, 3))  # 12 numbers, as (4, 3), but not one row per env
    message = r"^OperationalSpaceController: tip_pose must be finite with q's shape \(4, 3\)"
    with pytest.raises(ValueError, match=message):
        ctrl(0.0, q, np.zeros((4, 3)), tip_pose=tip, tip_velocity=tip)


class _BrokenPath:
    """A user's task path whose velocity is NaN from t = 1 s."""

    duration, space = 2.0, "task"

    def sample(self, t):
        velocity = np.array([np.nan if t >= 1.0 else 0.0, 0.0, 0.0])
        return np.array([0.6, 0.35, 0.0]), velocity, np.zeros(3)


def test_a_trajectory_s_non_finite_sample_is_blamed_on_the_trajectory():
    ctrl = OperationalSpaceController()
    ctrl.reset([_BrokenPath(), _BrokenPath()])
    with pytest.raises(ValueError, match=exactly(
        "the trajectory gave a non-finite desired velocity array([nan,  0.,  0.]) (env 0) at t=1.0"
    )):  # fmt: skip
        ctrl(1.0, np.tile(Q, (2, 1)), np.zeros((2, 3)))


def test_a_directory_given_for_a_file_is_called_one(tmp_path):
    with pytest.raises(
        ValueError, match=exactly(f"controller config file {str(tmp_path)!r} is a directory, not a file")
    ):
        load_controller_config(tmp_path)
    with pytest.raises(ValueError, match=exactly(
        f"robot model must be one of ['seed', 'pumasim'] or a model file path, got {str(tmp_path)!r} "
        "(a directory, not a file)"
    )):  # fmt: skip
        make_controller("osc", model=str(tmp_path))


def test_computed_torque_refuses_a_path_out_of_reach_at_reset_naming_the_time():
    """As spline_pd does at its knots, not at the step of the episode that reaches the bad target."""
    from puma_env.trajectories import line

    ctrl = make_controller("computed_torque")
    with pytest.raises(ValueError, match=r"^the path leaves the arm's reach at t = 4\.\d{3} s: target \["):
        ctrl.reset(line((0.5, 0.3), (2.0, 0.3)))


@pytest.mark.parametrize(("q_shape", "dq_shape"), [((1, 3), (3,)), ((3,), (1, 3))])
def test_one_envs_q_and_dq_in_two_shapes_say_they_must_match(circle, q_shape, dq_shape):
    ctrl = OperationalSpaceController()
    ctrl.reset(circle)
    message = f"q and dq must have the same shape, (3,) or (1, 3), got {q_shape} and {dq_shape}"
    with pytest.raises(ValueError, match=exactly(message)):
        ctrl(0.0, Q.reshape(q_shape), np.zeros(dq_shape))
