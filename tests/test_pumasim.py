"""The course simulator's geometry and plant against its sample log and the full PUMA chain."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from benchmarks.pumasim.log import load_log
from puma_env import kinematics as kin
from puma_env import model as pm
from puma_env import puma560

PRINT_QUANTUM = 1e-6  # the log prints six decimals


def test_log_tip_pose_from_its_q_with_the_puma_geometry() -> None:
    log = load_log()
    pose = kin.forward_puma(log.q)
    assert np.max(np.abs(pose[:, :2] - log.pose[:, :2])) <= 1e-5
    # alpha = q1 + q2 + q3 exactly: every residual is a whole number of print quanta (the log rounds
    # q1, q2, q3 and alpha separately), and at most one of them.
    quanta = (log.pose[:, 2] - pose[:, 2]) / PRINT_QUANTUM
    assert np.max(np.abs(quanta - np.round(quanta))) * PRINT_QUANTUM <= 1e-9
    assert np.max(np.abs(np.round(quanta))) <= 1


def test_seed_chain_misses_the_log_where_the_elbow_bends() -> None:
    """The seed's L1 = a2 + a3 is exact at q2 = 0 only: the log's move (q2 up to 0.18 rad) shows it."""
    log = load_log()
    seed = kin.forward(log.q, lengths=(0.4115, 0.4331, 0.16))
    error = np.hypot(*(seed[:, :2] - log.pose[:, :2]).T)
    bend = np.abs(log.q[:, 1])
    expected = abs(puma560.PUMA560.a3) * 2 * np.sin(bend / 2)  # the offset's chord
    assert np.max(np.abs(error - expected)) < 1e-5
    assert np.max(error) > 3e-3


@pytest.mark.parametrize("q", [(0.0, 0.0, 0.0), (0.3, -0.7, 1.1), (0.096, 0.967, -1.061), (-1.2, 2.0, -1.5)])
def test_puma_geometry_is_the_pumasim_plant_and_the_full_chain(q) -> None:
    q = np.array(q)
    plant = pm.load_model(plant="pumasim")
    data = mujoco.MjData(plant)
    data.qpos[:] = q
    mujoco.mj_kinematics(plant, data)
    chain = puma560.full_chain_spec().compile()
    chain_data = mujoco.MjData(chain)
    chain_data.qpos[[0, 1, 3]] = q
    mujoco.mj_kinematics(chain, chain_data)
    pose = kin.forward_puma(q)
    for xpos in (data.site(pm.TIP_SITE).xpos, chain_data.site("tip").xpos):
        np.testing.assert_allclose(xpos[[0, 2]], pose[:2], atol=1e-12)


def test_puma_jacobians_match_central_differences() -> None:
    rng = np.random.default_rng(0)
    q, dq = rng.uniform(-1.5, 1.5, (2, 3))
    eps = 1e-6
    numeric = np.stack(
        [(kin.forward_puma(q + eps * e) - kin.forward_puma(q - eps * e)) / (2 * eps) for e in np.eye(3)], axis=-1
    )
    np.testing.assert_allclose(kin.jacobian_puma(q), numeric, atol=1e-8)
    numeric_dot = (kin.jacobian_puma(q + eps * dq) - kin.jacobian_puma(q - eps * dq)) / (2 * eps)
    np.testing.assert_allclose(kin.jacobian_dot_puma(q, dq), numeric_dot, atol=1e-7)


@pytest.mark.parametrize("elbow", ["down", "up"])
def test_puma_inverse_round_trip(elbow) -> None:
    q = np.array([[0.096, 0.967, -1.061], [0.4, 0.3, -0.2]])
    if elbow == "up":
        q = kin.inverse_puma(kin.forward_puma(q), elbow="up")
    np.testing.assert_allclose(
        kin.forward_puma(kin.inverse_puma(kin.forward_puma(q), elbow=elbow)), kin.forward_puma(q), atol=1e-12
    )
    if elbow == "down":
        np.testing.assert_allclose(kin.inverse_puma(kin.forward_puma(q), elbow="down"), q, atol=1e-12)


def test_bad_geometry_names_the_value() -> None:
    with pytest.raises(ValueError, match="d4 > 0"):
        kin.forward_puma(np.zeros(3), geometry=puma560.PumaGeometry(0.4318, -0.0203, 0.0, 0.16))
