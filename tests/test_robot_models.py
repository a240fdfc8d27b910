"""Controllers on a robot model (``make_controller(name, model=...)``) and handed a tracker's tip."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from controllers import CONTROLLER_NAMES, make_controller
from puma_env import kinematics
from puma_env.model import load_model
from puma_env.puma560 import PUMA560
from puma_env.trajectories import preset

Q = np.array([[0.1, 1.0, -1.1], [0.3, 0.8, -0.9]])
DQ = np.array([[0.2, -0.1, 0.3], [-0.4, 0.5, 0.1]])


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


def test_spline_pd_on_the_puma_geometry_solves_the_path_on_it():
    controller = make_controller("spline_pd", model="pumasim")
    path = preset("circle")
    controller.reset(path)
    times = np.linspace(0.0, path.duration, 7)
    q = controller.joint_trajectory.sample(times)[0]
    np.testing.assert_allclose(kinematics.forward_puma(q), path.sample(times)[0], atol=1e-6)  # cubic between knots
    seed = make_controller("spline_pd")
    seed.reset(path)
    q_seed = seed.joint_trajectory.sample(times)[0]
    assert np.abs(kinematics.forward_puma(q_seed) - path.sample(times)[0]).max() > 1e-3  # the seed chain's is not


@pytest.mark.parametrize("name", ["osc", "osc_observer", "jacobian_transpose"])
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
