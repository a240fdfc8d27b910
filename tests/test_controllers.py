"""The controllers package as a whole: saturation, input checks, separation from the plant, the
batch against its envs one by one, and the configs."""

from __future__ import annotations

import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
from controller_references import SEED_KP, SEED_KV, states_near
from stubs import Fixed

from controllers import (
    CONFIG_DIR,
    CONTROLLER_NAMES,
    ComputedTorqueConfig,
    ComputedTorqueController,
    JacobianTransposeController,
    JointSplineController,
    JTConfig,
    MPCConfig,
    MPCController,
    NominalModel,
    ObserverOSC,
    OperationalSpaceController,
    OSCConfig,
    OSCObserverConfig,
    SplinePDConfig,
    TorqueController,
    load_controller_config,
    make_controller,
    torques_to_action,
)
from puma_env import kinematics
from puma_env.model import load_model, set_payload, torque_limits
from puma_env.trajectories import APPROACH_CONFIGURATION, min_duration_spline, preset

# --- saturation, inputs, separation from the plant ----------------------------------------------


def test_torques_are_clipped_and_saturation_reported():
    far = Fixed(tuple(kinematics.forward(np.array([0.8, -0.5, 1.2]))))  # reachable, far from q = 0
    q, dq = np.zeros(3), np.zeros(3)
    limits = torque_limits()
    for ctrl in (OperationalSpaceController(), JacobianTransposeController(), JointSplineController()):
        ctrl.reset(far)
        tau = ctrl(0.0, q, dq)
        assert np.all(np.abs(tau) <= limits)
        assert ctrl.saturated.dtype == bool and ctrl.saturated.shape == (3,)
        assert ctrl.saturated.any()
        np.testing.assert_array_equal(np.abs(tau[ctrl.saturated]), limits[ctrl.saturated])
        assert np.all(np.abs(tau[~ctrl.saturated]) < limits[~ctrl.saturated])
        assert isinstance(ctrl, TorqueController)


def test_torques_to_action():
    limits = torque_limits()
    action = torques_to_action(np.array([78.2, -200.0, 20.1]), limits)
    assert action.dtype == np.float32
    np.testing.assert_allclose(action, [0.5, -1.0, 1.0], rtol=1e-7)
    with pytest.raises(ValueError, match=re.escape("tau must be 3 finite torques [Nm], got array([1., 2.])")):
        torques_to_action(np.array([1.0, 2.0]), limits)


def test_inputs_are_checked(circles):
    ctrl = OperationalSpaceController()
    with pytest.raises(RuntimeError, match=re.escape("call OperationalSpaceController.reset(trajectory) first")):
        ctrl(0.0, np.zeros(3), np.zeros(3))
    ctrl.reset(circles)
    one_env = "(3,) or (1, 3) [rad]: the controller was reset for 1 env"
    with pytest.raises(ValueError, match=re.escape(f"q must have shape {one_env}, got shape (2,)")):
        ctrl(0.0, np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match=re.escape(f"q must have shape {one_env}, got shape (2, 3)")):
        ctrl(np.zeros(2), np.zeros((2, 3)), np.zeros((2, 3)))
    ctrl.reset([circles, circles])
    with pytest.raises(
        ValueError,
        match=re.escape("q must have shape (2, 3) [rad]: the controller was reset for 2 envs, got shape (3,)"),
    ):
        ctrl(0.0, np.zeros(3), np.zeros(3))
    ctrl.reset(circles)
    with pytest.raises(ValueError, match=re.escape("dq must be finite [rad/s], got array([ 0., nan,  0.])")):
        ctrl(0.0, np.array([0.0, 1.1, -1.1]), np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match=re.escape("OperationalSpaceController tracks task-space trajectories")):
        ctrl.reset(min_duration_spline(np.zeros(3), APPROACH_CONFIGURATION))


def test_controllers_never_touch_the_plant(circles):
    t, q, dq = states_near(circles, [3.0], np.random.default_rng(5))[0]
    before = [OperationalSpaceController(), JacobianTransposeController(), JointSplineController()]
    plant = load_model(payload=2.0, friction_scale=1.5)
    data = mujoco.MjData(plant)
    data.qpos[:], data.qvel[:] = q, dq
    mujoco.mj_step(plant, data, nstep=5)
    snapshot = {name: getattr(data, name).copy() for name in ("qpos", "qvel", "qacc", "qfrc_bias", "ctrl")}
    after = [OperationalSpaceController(), JacobianTransposeController(), JointSplineController()]
    # A nominal model built from the plant's model is a copy: later edits do not reach it.
    from_plant = NominalModel(plant)
    gravity = from_plant.gravity(q)
    set_payload(plant, 5.0)
    np.testing.assert_array_equal(from_plant.gravity(q), gravity)
    for first, second in zip(before, after, strict=True):
        first.reset(circles)
        second.reset(circles)
        np.testing.assert_array_equal(first(t, data.qpos, data.qvel), second(t, data.qpos, data.qvel))
    for name, value in snapshot.items():
        np.testing.assert_array_equal(getattr(data, name), value)


# --- the batch ----------------------------------------------------------------------------------


def batch_controllers():
    return [
        OperationalSpaceController(),
        OperationalSpaceController(OSCConfig(friction_compensation=True)),
        JacobianTransposeController(),
        JointSplineController(),
    ]


def test_a_batch_equals_its_envs_one_by_one(circles):
    """(N, 3) states of envs on different paths and times give the rows of N single-env calls."""
    circle = preset("circle")
    trajectories = [circles, circle, circles, preset("blended_circles"), circle]
    times = np.array([0.7, 1.2, 6.3, 12.0, 3.3])
    rng = np.random.default_rng(7)
    states = [states_near(traj, [t], rng)[0] for traj, t in zip(trajectories, times, strict=True)]
    q = np.array([s[1] for s in states])
    dq = np.array([s[2] for s in states])
    for batched, single in zip(batch_controllers(), batch_controllers(), strict=True):
        batched.reset(trajectories)
        tau = batched(times, q, dq)
        assert tau.shape == (5, 3) and batched.saturated.shape == (5, 3)
        for k in range(5):
            single.reset(trajectories[k])
            np.testing.assert_allclose(tau[k], single(times[k], q[k], dq[k]), rtol=1e-12, atol=1e-10)
            assert single(times[k], q[k][None], dq[k][None]).shape == (1, 3)  # (1, 3) stays (1, 3)
        # One time for all: the same torques as the array of equal times.
        np.testing.assert_allclose(batched(2.0, q, dq), batched(np.full(5, 2.0), q, dq), rtol=0, atol=0)


def test_reset_of_some_envs(circles):
    circle = preset("circle")
    ctrl = JointSplineController()
    ctrl.reset([circles, circles, circles])
    # Equal paths share one joint spline, built once.
    assert ctrl.joint_trajectories[0] is ctrl.joint_trajectories[2]
    ctrl.reset(circle, env_ids=[1])
    assert ctrl.trajectories == (circles, circle, circles)
    assert ctrl.joint_trajectories[0] is ctrl.joint_trajectories[2] is not ctrl.joint_trajectories[1]
    q = np.tile(kinematics.inverse(circle.sample(0.0)[0]), (3, 1))
    single = JointSplineController()
    single.reset(circle)
    np.testing.assert_allclose(ctrl(0.0, q, np.zeros((3, 3)))[1], single(0.0, q[1], np.zeros(3)), atol=1e-12)
    with pytest.raises(ValueError, match=re.escape("env_ids must be a 1-d sequence of ints in [0, 3), got [3]")):
        ctrl.reset(circle, env_ids=[3])
    with pytest.raises(ValueError, match=re.escape("env_ids must not repeat, got [0, 0]")):
        ctrl.reset(circle, env_ids=[0, 0])
    with pytest.raises(ValueError, match=re.escape("3 trajectories for 2 env_ids")):
        ctrl.reset([circle, circle, circle], env_ids=[0, 1])
    with pytest.raises(RuntimeError, match=re.escape("reset(trajectories) without env_ids first")):
        JointSplineController().reset(circle, env_ids=[0])


def test_batch_inputs_are_checked(circles):
    ctrl = OperationalSpaceController()
    ctrl.reset([circles] * 4)
    q = np.tile(kinematics.inverse(circles.sample(0.0)[0]), (4, 1))
    four = "q must have shape (4, 3) [rad]: the controller was reset for 4 envs"
    with pytest.raises(ValueError, match=re.escape(f"{four}, got shape (3,)")):
        ctrl(0.0, q[0], np.zeros(3))
    with pytest.raises(ValueError, match=re.escape("t must be a float or an array of shape (4,) [s], got shape (2,)")):
        ctrl(np.zeros(2), q, np.zeros((4, 3)))
    dq = np.zeros((4, 3))
    dq[2, 1] = np.inf
    with pytest.raises(ValueError, match=re.escape("dq must be finite [rad/s] (env 2), got array([ 0., inf,  0.])")):
        ctrl(0.0, q, dq)
    with pytest.raises(ValueError, match=re.escape("t must be finite [s] (env 1), got nan")):
        ctrl(np.array([0.0, np.nan, 0.0, 0.0]), q, np.zeros((4, 3)))


def test_a_batch_through_a_singular_pose_stays_finite_and_within_limits(circles):
    singular = np.array([math.pi / 2, -math.pi / 2, 0.0])  # the seed's A4 ii)
    near = np.array([0.0, math.pi / 2, 0.01])  # A4 iii)
    q = np.stack([singular, near, kinematics.inverse(circles.sample(1.0)[0])])
    dq = np.array([[0.1, -0.1, 0.05], [0.0, 0.2, 0.0], [0.0, 0.0, 0.0]])
    for ctrl in batch_controllers():
        ctrl.reset([circles] * 3)
        tau = ctrl(np.array([1.0, 1.0, 1.0]), q, dq)
        assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= torque_limits())
    lam = OperationalSpaceController().task_inertia(q)
    assert lam.shape == (3, 3, 3) and np.linalg.eigvalsh(lam).max() <= 1e4 * (1 + 1e-9)


def test_torques_to_action_on_a_batch():
    limits = torque_limits()
    tau = np.array([[78.2, -200.0, 20.1], [0.0, 44.7, -10.05]])
    np.testing.assert_allclose(torques_to_action(tau, limits), [[0.5, -1.0, 1.0], [0.0, 0.5, -0.5]], rtol=1e-7)
    with pytest.raises(ValueError, match=re.escape("tau must be 3 finite torques [Nm]")):
        torques_to_action(np.array([[0.0, np.nan, 0.0]]), limits)


# --- configs ------------------------------------------------------------------------------------


def test_shipped_configs_load():
    assert sorted(p.stem for p in CONFIG_DIR.glob("*.yaml")) == sorted(CONTROLLER_NAMES)
    assert load_controller_config(CONFIG_DIR / "osc.yaml") == OSCConfig()
    assert load_controller_config(CONFIG_DIR / "osc_friction.yaml") == OSCConfig(friction_compensation=True)
    assert load_controller_config(CONFIG_DIR / "osc_observer.yaml") == OSCObserverConfig()
    assert load_controller_config(CONFIG_DIR / "jacobian_transpose.yaml") == JTConfig()
    assert load_controller_config(CONFIG_DIR / "spline_pd.yaml") == SplinePDConfig()
    assert OSCConfig().kp == SEED_KP and OSCConfig().kv == SEED_KV
    assert JTConfig().kp == SEED_KP and JTConfig().kv == SEED_KV
    kinds = {name: type(make_controller(name)) for name in CONTROLLER_NAMES}
    assert kinds == {
        "osc": OperationalSpaceController,
        "osc_friction": OperationalSpaceController,
        "osc_observer": ObserverOSC,
        "jacobian_transpose": JacobianTransposeController,
        "spline_pd": JointSplineController,
        "computed_torque": ComputedTorqueController,
        "mpc": MPCController,
    }
    assert load_controller_config(CONFIG_DIR / "computed_torque.yaml") == ComputedTorqueConfig()
    assert load_controller_config(CONFIG_DIR / "mpc.yaml") == MPCConfig()
    assert make_controller("osc_friction").config.friction_compensation is True


def test_make_controller_from_another_directory(tmp_path: Path):
    (tmp_path / "osc.yaml").write_text("type: osc\nkp: [100, 100, 10]\n")
    assert make_controller("osc", config_dir=tmp_path).config == OSCConfig(kp=(100.0, 100.0, 10.0))
    with pytest.raises(ValueError, match=re.escape("controller config file")):
        make_controller("spline_pd", config_dir=tmp_path)
    with pytest.raises(
        ValueError,
        match=re.escape(
            "unknown controller 'pid'; valid: osc, osc_friction, osc_observer, jacobian_transpose, spline_pd"
        ),
    ):
        make_controller("pid")  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("mapping", "message"),
    [
        (
            {"type": "osc", "kpp": [1, 2, 3]},
            "controller config: unknown key 'kpp' for type 'osc'; valid keys: ['friction_compensation', "
            "'friction_smoothing', 'kp', 'kv', 'singularity_damping', 'type']",
        ),
        (
            {"type": "pid"},
            "controller config: 'type' must be one of ['computed_torque', 'jacobian_transpose', 'mpc', 'osc', "
            "'osc_observer', 'spline_pd'], got 'pid'",
        ),
        (
            {"type": "osc", "kp": [1, 2]},
            "controller config: kp must be a list of 3 finite numbers >= 0 [1/s^2], got 2 values: [1, 2]",
        ),
        (
            {"type": "jacobian_transpose", "kv": [1, -2, 3]},
            "controller config: kv must be a list of 3 finite numbers >= 0 [N s/m, N s/m, Nm s/rad]; "
            "negative gain -2 in [1, -2, 3]",
        ),
        (
            {"type": "spline_pd", "kp": [1, float("inf"), 3]},
            "controller config: kp must be a list of 3 finite numbers >= 0 [Nm/rad], got [1, inf, 3]",
        ),
        (
            {"type": "osc", "kp": "2500"},
            "controller config: kp must be a list of 3 finite numbers >= 0 [1/s^2], got '2500'",
        ),
        (
            {"type": "osc", "friction_compensation": 1},
            "controller config: friction_compensation must be true or false, got 1",
        ),
        (
            {"type": "osc", "singularity_damping": 0},
            "controller config: singularity_damping must be a finite number > 0 [1/kg], got 0",
        ),
        (
            {"type": "spline_pd", "elbow": "left"},
            "controller config: elbow must be one of ['down', 'up'], got 'left'",
        ),
    ],
)
def test_config_errors_are_exact(mapping, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        load_controller_config(mapping)


def test_config_file_errors(tmp_path: Path):
    path = tmp_path / "bad.yaml"
    path.write_text("type: spline_pd\nknot_spacing: -0.1\n")
    with pytest.raises(
        ValueError, match=f"^{re.escape(f'{path}: knot_spacing must be a finite number > 0 [s], got -0.1')}$"
    ):
        load_controller_config(path)
    path.write_text("- 1\n- 2\n")
    with pytest.raises(ValueError, match=re.escape("must be a mapping with a 'type' key, got [1, 2]")):
        load_controller_config(path)


def test_resetting_some_envs_clears_only_their_saturation_flags():
    far = Fixed(tuple(kinematics.forward(np.array([0.8, -0.5, 1.2]))))
    ctrl = OperationalSpaceController()
    ctrl.reset([far, far])
    ctrl(0.0, np.zeros((2, 3)), np.zeros((2, 3)))
    logged = ctrl.saturated  # as a loop logs it, without a copy
    before = logged.copy()
    assert before.any(axis=1).all()
    ctrl.reset(far, env_ids=[0])
    np.testing.assert_array_equal(ctrl.saturated, [[False, False, False], before[1]])
    np.testing.assert_array_equal(logged, before)  # before: the reset cleared the logged row too
    logged[:] = False
    np.testing.assert_array_equal(ctrl.saturated[1], before[1])  # nor does writing to it change the controller


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_the_last_calls_flags_have_the_batchs_shape_before_its_first_call(name):
    # Before: (3,) for a batch of 4, from the single-env shape set at construction.
    ctrl = make_controller(name)
    flags = {"saturated": (4, 3), "fallback": (4,), "disturbance_estimate": (4, 3)}
    ctrl.reset([preset("circle")] * 4)
    for attribute, shape in flags.items():
        if hasattr(ctrl, attribute):
            value = getattr(ctrl, attribute)
            assert value.shape == shape and not value.any(), attribute
    ctrl.reset(preset("circle"))  # one trajectory, not a sequence of one: the single env's shapes
    assert all(getattr(ctrl, a).shape == shape[1:] for a, shape in flags.items() if hasattr(ctrl, a))
    q = kinematics.inverse(np.asarray(preset("circle").sample(0.0)[0]))
    ctrl(0.0, q, np.zeros(3))  # a call on one (3,) state, then a new batch of 4
    ctrl.reset([preset("circle")] * 4)
    assert all(getattr(ctrl, a).shape == shape for a, shape in flags.items() if hasattr(ctrl, a))


def test_a_hand_built_controller_refuses_a_siblings_config():
    # Before: OSC took the observer's config (a subclass of its own) and ignored the observer.
    from controllers import MPCConfig, ObserverOSC, OSCObserverConfig

    with pytest.raises(ValueError, match=r"^config must be a OSCConfig, got OSCObserverConfig$"):
        OperationalSpaceController(OSCObserverConfig())
    with pytest.raises(ValueError, match=r"^config must be a OSCObserverConfig, got MPCConfig$"):
        ObserverOSC(MPCConfig())


def test_a_torque_exactly_at_its_limit_is_not_saturated():
    from controllers.base import clip_torques

    tau, saturated = clip_torques(np.array([1.0, -2.0, 3.5]), np.array([1.0, 2.0, 3.0]))
    assert tau.tolist() == [1.0, -2.0, 3.0] and saturated.tolist() == [False, False, True]


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_make_controller_builds_each_controller_on_the_robot_model_asked_for(name):
    from puma_env.robot_model import load_robot_model

    expected = NominalModel(load_robot_model("pumasim"))
    nominal = make_controller(name, model="pumasim").nominal
    np.testing.assert_array_equal(np.asarray(nominal.link_lengths), np.asarray(expected.link_lengths))
    np.testing.assert_array_equal(nominal.joint_offsets, expected.joint_offsets)
    assert nominal.joint_offsets.any()  # a model apart from the seed's


def test_make_controller_takes_overrides_checked_as_the_files_settings():
    ctrl = make_controller("osc_friction", overrides={"kp": [100, 100, 100]})
    assert ctrl.config == OSCConfig(kp=(100.0, 100.0, 100.0), friction_compensation=True)  # the rest from the file
    np.testing.assert_array_equal(ctrl.kp, [100.0, 100.0, 100.0])
    with pytest.raises(ValueError, match=r"^osc has no setting 'kpp'; its settings: kp, kv, friction_compensation"):
        make_controller("osc", overrides={"kpp": 1.0})
    with pytest.raises(ValueError, match=r"^kp must be a list of 3 finite numbers >= 0"):
        make_controller("osc", overrides={"kp": (-1.0, 1.0, 1.0)})
