"""Controllers on a robot model (``make_controller(name, model=...)``) and handed a tracker's tip."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from messages import exactly

from controllers import CONTROLLER_NAMES, make_controller
from puma_env import kinematics
from puma_env.model import load_model
from puma_env.puma560 import PUMA560
from puma_env.robot_model import kinematics_of, load_robot_model
from puma_env.trajectories import preset

Q = np.array([[0.1, 1.0, -1.1], [0.3, 0.8, -0.9]])
DQ = np.array([[0.2, -0.1, 0.3], [-0.4, 0.5, 0.1]])


class Plain:
    """A controller whose call takes no tip keywords: 1 Nm on every joint."""

    def reset(self, trajectories, env_ids=None):
        pass

    def __call__(self, t, q, dq):
        return np.ones_like(q)


class PoseOnly(Plain):
    """A controller whose call takes the tip's pose but not its velocity: not the protocol's call."""

    def __call__(self, t, q, dq, tip_pose=None):
        return np.ones_like(q)


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_every_controller_takes_its_dynamics_and_kinematics_from_the_model(name):
    controller = make_controller(name, model="pumasim")
    plant = load_model(plant="pumasim")
    data = mujoco.MjData(plant)
    data.qpos[:], data.qvel[:] = Q[0], DQ[0]
    mujoco.mj_forward(plant, data)
    mass = np.zeros((3, 3))
    mujoco.mj_fullM(plant, data, mass)
    model_mass, bias = controller.nominal.dynamics(Q[0], DQ[0])
    np.testing.assert_allclose(model_mass, mass, atol=1e-12)
    np.testing.assert_allclose(bias, data.qfrc_bias, atol=1e-12)
    np.testing.assert_allclose(controller.nominal.viscous, plant.dof_damping)
    tip = kinematics.forward(controller.nominal.chain_angles(Q), controller.nominal.link_lengths)
    np.testing.assert_allclose(tip, kinematics.forward_puma(Q, PUMA560), atol=1e-15)
    assert make_controller(name, model="seed").nominal.joint_offsets.tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize(("name", "atol"), [("spline_pd", 1e-6), ("computed_torque", 1e-12)])  # cubic between knots
def test_joint_space_laws_on_the_puma_geometry_solve_the_path_on_it(name, atol):
    controller = make_controller(name, model="pumasim")
    path = preset("circle")
    controller.reset(path)
    times = np.linspace(0.0, path.duration, 7)
    q = controller.joint_trajectory.sample(times)[0]
    np.testing.assert_allclose(kinematics.forward_puma(q), path.sample(times)[0], atol=atol)
    seed = make_controller(name)
    seed.reset(path)
    q_seed = seed.joint_trajectory.sample(times)[0]
    assert np.abs(kinematics.forward_puma(q_seed) - path.sample(times)[0]).max() > 1e-3  # the seed chain's is not


@pytest.mark.parametrize("name", ["osc", "osc_observer", "jacobian_transpose", "mpc"])
def test_task_space_laws_close_their_loop_on_a_tracker_tip(name):
    path = preset("circle")
    own = kinematics.forward_and_velocity(Q, DQ)  # what the seed model computes itself

    def torques(**tip):
        controller = make_controller(name)
        controller.reset([path, path])
        return controller(np.zeros(2), Q, DQ, **tip)

    plain = torques()
    np.testing.assert_allclose(torques(tip_pose=own[0], tip_velocity=own[1]), plain, atol=1e-9)
    moved = own[0] + np.array([0.01, 0.0, 0.0])
    assert not np.allclose(torques(tip_pose=moved, tip_velocity=own[1]), plain)


def test_a_tip_needs_both_keywords_and_the_state_shape():
    controller = make_controller("osc")
    controller.reset(preset("circle"))
    with pytest.raises(ValueError, match="pass tip_pose and tip_velocity together"):
        controller(0.0, Q[0], DQ[0], tip_pose=np.zeros(3))
    with pytest.raises(ValueError, match=r"tip_velocity must be finite with q's shape \(1, 3\)"):
        controller(0.0, Q[0], DQ[0], tip_pose=np.zeros(3), tip_velocity=np.full(3, np.nan))


def test_an_unknown_model_is_named():
    with pytest.raises(ValueError, match="robot model must be one of \\['seed', 'pumasim'\\] or a model file path"):
        make_controller("osc", model="puma")


def test_puma_eval_adds_each_baseline_on_the_scenarios_models_and_names_bad_ones():
    from train.evaluation.scenarios import SCENARIOS
    from train.evaluation.selection import on_robot_models, select_controllers
    from train.evaluation.specs import BASELINES, ControllerSpec, UsageError

    specs = [ControllerSpec(name) for name in BASELINES] + [ControllerSpec("sac_torque", "learned")]
    names = [s.name for s in on_robot_models(specs, [SCENARIOS["nominal"], SCENARIOS["pumasim"]])]
    assert names == [*BASELINES, *(f"{b}@pumasim" for b in BASELINES), "sac_torque"]
    assert [s.name for s in on_robot_models(specs, [SCENARIOS["nominal"]])] == [s.name for s in specs]
    chosen, _ = select_controllers(["osc@pumasim", "osc"], [], [], True)
    assert [s.name for s in chosen] == ["osc@pumasim", "osc"]
    for bad, message in (("osc@puma", "robot model must be one of"),
                         ("sac_torque@pumasim", "NAME sac_torque is no baseline or learned policy")):  # fmt: skip
        with pytest.raises(UsageError, match=message):
            select_controllers([bad], [], [], True)  # no learned policy given: sac_torque is unknown


def test_a_learned_policy_on_a_robot_model_sees_its_tip_through_that_model():
    from puma_env.model import link_lengths, load_model
    from train.evaluation.episodes import Run, batch_env
    from train.evaluation.scenarios import SCENARIOS
    from train.evaluation.selection import select_controllers
    from train.evaluation.specs import discover_policies

    shipped, _ = discover_policies()
    chosen, _ = select_controllers(["ppo_torque@pumasim", "sac_residual@pumasim", "ppo_torque"], shipped, [], True)
    on_model, residual, plain = chosen
    assert on_model.path == plain.path and on_model.env_overrides == {**plain.env_overrides, "robot_model": "pumasim"}
    run = Run(SCENARIOS["pumasim"], 0)
    venv = batch_env(on_model, [run])
    try:
        assert venv.options.robot_model == "pumasim" and venv.core.sensing.sees_truth  # its model is the plant's
    finally:
        venv.close()
    venv = batch_env(residual, [run])
    try:  # the residual policy's base controller is built on the model too
        assert venv.options.residual_controller.nominal.link_lengths == link_lengths(load_model(plant="pumasim"))
    finally:
        venv.close()


def test_split_controller_hands_the_tip_to_the_parts_that_take_it():
    from puma_env.sensing import takes_tip
    from train.evaluation.split import SplitController

    osc = make_controller("osc")
    split = SplitController([osc, Plain()], [[0], [1]])
    split.reset([preset("circle")] * 2)
    own = kinematics.forward_and_velocity(Q, DQ)
    tau = split(np.zeros(2), Q, DQ, tip_pose=own[0] + 0.01, tip_velocity=own[1])
    assert takes_tip(osc) and not takes_tip(Plain()) and not takes_tip(PoseOnly()) and takes_tip(split)
    np.testing.assert_array_equal(tau[1], 1.0)
    reference = make_controller("osc")
    reference.reset(preset("circle"))
    np.testing.assert_allclose(tau[0], reference(0.0, Q[0], DQ[0], tip_pose=own[0][0] + 0.01, tip_velocity=own[1][0]))


@pytest.mark.parametrize("base", [Plain, PoseOnly])
def test_a_residual_base_that_takes_no_tip_runs_beside_a_tracker(base):
    import gymnasium as gym

    env = gym.make("PumaTrack-v0", action_mode="residual", residual_controller=base(), sensors="encoders+tracker")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(3))
    np.testing.assert_array_equal(info["torque"], 1.0)


@pytest.mark.slow  # two whole 20 s C4 episodes on the course simulator, about 4 s
@pytest.mark.parametrize(("name", "bound_mm"), [("osc_observer@pumasim", 0.05), ("osc@pumasim", 1.1)])
def test_c4_on_the_course_simulator_on_the_identified_model(name, bound_mm):
    """C4 on pumasim, seed 0, the seed's gains (``puma-eval --scenarios pumasim`` prints the rows)."""
    from train.evaluation.episodes import run_episode
    from train.evaluation.scenarios import SCENARIOS
    from train.evaluation.specs import ControllerSpec

    log = run_episode(ControllerSpec(name), SCENARIOS["pumasim"], 0)
    assert np.sqrt(np.mean(log.position_error**2)) * 1e3 <= bound_mm


@pytest.mark.parametrize("name", ["seed", "pumasim"])
def test_an_edit_of_a_loaded_robot_model_reaches_no_other_caller(name):
    from puma_env.model import set_payload
    from puma_env.robot_model import load_robot_model

    q = np.array([0.1, 1.0, -1.1])
    before = make_controller("osc", model=name).nominal.gravity(q)
    edited = load_robot_model(name)
    set_payload(edited, 5.0)
    edited.body_mass[1] *= 2.0
    assert load_robot_model(name) is not edited
    np.testing.assert_array_equal(
        load_robot_model(name).body_mass, load_model(plant=name.replace("seed", "default")).body_mass
    )
    np.testing.assert_array_equal(make_controller("osc", model=name).nominal.gravity(q), before)


_MODEL_FILE = "geometry: {a2: %s, a3: %s, d4: 0.4331, l3: %s}\njoints: {extra_inertia: %s}\n"
_LINK = "must be a finite number in [0.001, 10] [m], got "
_OFFSET = "geometry.a3 must be a finite number in [-10, 10] [m], got "
_INERTIA = "joints.extra_inertia must be a list of 3 finite numbers >= 0, got "


@pytest.mark.parametrize(
    ("values", "message"),
    [
        # Before: accepted, then inf link lengths deep inside a run (a traceback from kinematics).
        (("1.0e+300", "-0.0203", "0.16", "[0, 0, 0]"), "geometry.a2 " + _LINK + "1e+300"),
        # Before: MuJoCo's "fromto points too close in geom", naming neither the file nor the key.
        (("0.4318", "-0.0203", "0", "[0, 0, 0]"), "geometry.l3 " + _LINK + "0"),
        (("0.4318", "-0.0203", "1.0e-12", "[0, 0, 0]"), "geometry.l3 " + _LINK + "1e-12"),
        (("431.8", "-0.0203", "0.16", "[0, 0, 0]"), "geometry.a2 " + _LINK + "431.8"),  # in mm
        (("0.4318", "-20.3", "0.16", "[0, 0, 0]"), _OFFSET + "-20.3"),
        (("0.4318", "true", "0.16", "[0, 0, 0]"), _OFFSET + "True"),
        # Before: accepted as an inertia of 1 kg m^2 (NumPy reads true as 1), while geometry refused true.
        (("0.4318", "-0.0203", "0.16", "[true, 0, 0]"), _INERTIA + "[True, 0, 0]"),
        (("0.4318", "-0.0203", "0.16", "['1', 0, 0]"), _INERTIA + "['1', 0, 0]"),
    ],
)
def test_a_model_file_out_of_a_robots_bounds_is_refused_naming_the_file_and_the_key(values, message, tmp_path):
    path = tmp_path / "model.yaml"
    path.write_text(_MODEL_FILE % values)
    with pytest.raises(ValueError, match=exactly(f"{path}: {message}")):
        load_robot_model(path)
    with pytest.raises(ValueError, match=exactly(f"{path}: {message}")):
        gym.make("PumaTrack-v0", robot_model=path)


def test_a_model_file_at_the_bounds_of_its_lengths_loads(tmp_path):
    path = tmp_path / "model.yaml"
    path.write_text(_MODEL_FILE % ("10", "-10", "0.001", "[0.5, 0, 0]"))
    assert kinematics_of(load_robot_model(path)).lengths[2] == pytest.approx(0.001)
