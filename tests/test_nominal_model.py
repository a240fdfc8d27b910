"""The controllers' nominal model and the kinematics it shares with the env, against MuJoCo."""

from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest
from controller_references import mujoco_terms

from controllers import NominalModel
from puma_env import kinematics
from puma_env import model as puma_model
from puma_env.model import load_model


def test_nominal_model_matches_mj_forward():
    nominal = NominalModel()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, dq = rng.uniform(-1.0, 1.0, 3), rng.uniform(-2.0, 2.0, 3)
        mass, bias, _, _ = mujoco_terms(q, dq)
        np.testing.assert_allclose(nominal.mass_matrix(q), mass, rtol=0, atol=1e-12)
        np.testing.assert_allclose(nominal.bias(q, dq), bias, rtol=0, atol=1e-12)
        np.testing.assert_allclose(nominal.gravity(q), mujoco_terms(q, np.zeros(3))[1], rtol=0, atol=1e-12)
    # Armature is in M: at q = 0 M[2, 2] is the wrist's 0.179 plus its link inertia.
    assert nominal.mass_matrix(np.zeros(3))[2, 2] > 0.179
    dq = np.array([0.5, -0.005, 0.0])
    expected = np.array([10.0, 5.0, 0.5]) * dq + np.array([2.5, 1.2, 0.1]) * np.tanh(dq / 0.01)
    np.testing.assert_allclose(nominal.friction(dq), expected, rtol=1e-12)


@pytest.mark.parametrize(("payload", "plant"), [(0.0, "default"), (1.7, "default"), (0.0, "pumasim"), (1.7, "pumasim")])
def test_batched_dynamics_match_mj_fullm_and_mj_rne(payload, plant):
    """The numpy chain over a batch against MuJoCo's own M and bias, env by env (a payload is one
    more body of the chain: a model that has one gets it right too; pumasim's forearm offset too)."""
    model = load_model(payload=payload, plant=plant)
    nominal = NominalModel(model)
    rng = np.random.default_rng(11)
    q, dq = rng.uniform(-2.0, 2.0, (16, 3)), rng.uniform(-4.0, 4.0, (16, 3))
    mass, bias = nominal.dynamics(q, dq)
    assert mass.shape == (16, 3, 3) and bias.shape == (16, 3)
    data = mujoco.MjData(model)
    for k in range(16):
        data.qpos[:], data.qvel[:] = q[k], dq[k]
        mujoco.mj_forward(model, data)
        expected = np.zeros((3, 3))
        mujoco.mj_fullM(model, data, expected)
        rne = np.zeros(3)
        mujoco.mj_rne(model, data, 0, rne)
        np.testing.assert_allclose(mass[k], expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(bias[k], rne, rtol=0, atol=1e-12)


def test_nominal_model_rejects_a_non_planar_chain():
    spec = mujoco.MjSpec.from_file(str(puma_model.MODEL_XML))
    spec.joint("q2").axis = [0.0, 0.0, 1.0]
    with pytest.raises(ValueError, match=re.escape("must be a chain of hinges about world y")):
        NominalModel(spec.compile())


@pytest.mark.parametrize("smoothing", [0.0, -0.01, float("nan")])
def test_friction_refuses_a_smoothing_that_is_not_a_positive_number(smoothing):
    with pytest.raises(ValueError, match=re.escape(f"smoothing must be a finite number > 0 [rad/s], got {smoothing}")):
        NominalModel().friction(np.array([0.1, -0.2, 0.0]), smoothing=smoothing)


def test_jacobians_match_finite_differences():
    """J = dx/dq and J-dot of ``puma_env.kinematics`` (what the controllers use), and the nominal
    model's centre-of-mass Jacobians, against central differences over a batch."""
    rng = np.random.default_rng(1)
    q, dq = rng.uniform(-2.0, 2.0, (8, 3)), rng.uniform(-3.0, 3.0, (8, 3))
    h = 1e-6
    steps = h * np.eye(3)
    fd_jac = np.stack(
        [(kinematics.forward(q + steps[k]) - kinematics.forward(q - steps[k])) / (2 * h) for k in range(3)], axis=-1
    )
    # Central differences at h = 1e-6: rounding of order 1e-10 (3.0e-10, 1.1e-10 and 9.2e-11 here).
    np.testing.assert_allclose(kinematics.jacobian(q), fd_jac, rtol=0, atol=5e-9)
    fd_jdot = (kinematics.jacobian(q + h * dq) - kinematics.jacobian(q - h * dq)) / (2 * h)
    np.testing.assert_allclose(kinematics.jacobian_dot(q, dq), fd_jdot, rtol=0, atol=2e-9)
    nominal = NominalModel()

    def centres(qs):
        _, _, ex, ez = nominal.com_jacobians(qs)
        return np.stack([ex.sum(-1), ez.sum(-1)], axis=-1)  # (..., bodies, 2)

    jac_x, jac_z, _, _ = nominal.com_jacobians(q)
    fd_com = np.stack([(centres(q + steps[k]) - centres(q - steps[k])) / (2 * h) for k in range(3)], axis=-1)
    np.testing.assert_allclose(np.stack([jac_x, jac_z], axis=-2), fd_com, rtol=0, atol=1e-9)


@pytest.mark.parametrize("plant", ["default", "pumasim"])
def test_mass_matrix_rate_is_the_derivative_of_m_along_dq(plant):
    """dM/dt (in the observer's C^T dq = dM/dt dq - C dq) against central differences of M along dq."""
    nominal = NominalModel(load_model(payload=0.8, plant=plant))
    rng = np.random.default_rng(5)
    q, dq = rng.uniform(-2.0, 2.0, (8, 3)), rng.uniform(-3.0, 3.0, (8, 3))
    h = 1e-6
    fd = (nominal.mass_matrix(q + h * dq) - nominal.mass_matrix(q - h * dq)) / (2 * h)
    rate = nominal.mass_matrix_rate(q, dq)
    np.testing.assert_allclose(rate, fd, rtol=0, atol=1e-7)


def test_states_that_are_not_one_batch_or_not_numbers_are_named():
    # Before: NumPy's broadcast error from inside the dynamics, and a float conversion error.
    from controllers import OperationalSpaceController

    with pytest.raises(ValueError, match=r"^q of shape \(2, 3\) and dq of shape \(4, 3\) are not one batch of states$"):
        NominalModel().bias(np.zeros((2, 3)), np.zeros((4, 3)))
    assert NominalModel().bias(np.zeros((2, 3)), np.zeros(3)).shape == (2, 3)  # one dq for every q: a batch
    with pytest.raises(ValueError, match=r"^q must be real numbers, got 'abc'$"):
        OperationalSpaceController().task_inertia("abc")
