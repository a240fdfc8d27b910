"""The course simulator's geometry and plant against its sample log and the full PUMA chain."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from messages import exactly

import puma_env  # noqa: F401  (registers PumaTrack-v0)
from benchmarks.pumasim import checks
from benchmarks.pumasim.fit import fit_joints, fit_rows
from benchmarks.pumasim.log import load_log
from benchmarks.pumasim.replay import Law, replay
from puma_env import kinematics as kin
from puma_env import model as pm
from puma_env import puma560
from puma_env.puma560 import PUMASIM_JOINTS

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
    # Central differences at eps = 1e-6: 8.2e-11 and 5.4e-11 from the analytic ones here.
    np.testing.assert_allclose(kin.jacobian_puma(q), numeric, rtol=0, atol=1e-9)
    numeric_dot = (kin.jacobian_puma(q + eps * dq) - kin.jacobian_puma(q - eps * dq)) / (2 * eps)
    np.testing.assert_allclose(kin.jacobian_dot_puma(q, dq), numeric_dot, rtol=0, atol=1e-9)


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
    # The branch asked for: the forearm's angle from the upper arm's normal, q2 + delta, below pi/2 ("down").
    _, offset = kin.puma_chain(kin.PUMA560)
    forearm = kin.wrap_angle(kin.inverse_puma(kin.forward_puma(q), elbow=elbow)[:, 1] + offset[1] - np.pi / 2)
    assert np.all(forearm < 0) if elbow == "down" else np.all(forearm > 0)


def test_bad_geometry_names_the_value() -> None:
    shown = "PumaGeometry(a2=0.4318, a3=-0.0203, d4=0.0, l3=0.16)"
    with pytest.raises(
        ValueError, match=exactly(f"geometry must be finite (a2 >= 0, a3, d4 > 0, l3 >= 0) [m], got {shown}")
    ):
        kin.forward_puma(np.zeros(3), geometry=puma560.PumaGeometry(0.4318, -0.0203, 0.0, 0.16))


# --- the plant option ---------------------------------------------------------------------------


def test_pumasim_links_are_the_frozen_full_chain() -> None:
    """Rigid-body M and G of the pumasim plant equal the 6-link chain's (joints 1, 4, 6 frozen) over
    200 configurations; the default plant's lumping and seed chain differ from it."""
    comparison = checks.mass_matrix_comparison()
    dm, dg = comparison["pumasim plant"]
    assert dm < 1e-12 and dg < 1e-11
    dm_default, dg_default = comparison["default plant (lumped, seed chain)"]
    assert dm_default > 0.05 and dg_default > 1.0


def test_log_torques_are_pd_plus_the_pumasim_gravity() -> None:
    """tau = 400 (q_d - q) - 40 dq + G(q): to the log's printing (kp x 5e-7 rad = 2e-4 Nm)."""
    pumasim_rms, _ = checks.torque_residuals(pm.load_model(plant="pumasim"), coriolis=False, free_gains=False)
    default_rms, _ = checks.torque_residuals(pm.load_model(), coriolis=False, free_gains=False)
    assert np.all(pumasim_rms < 1e-3)
    assert np.all(default_rms[:2] > 0.3)


def test_step_replay_on_the_pumasim_plant_within_2_mrad() -> None:
    plant = pm.load_model(plant="pumasim")
    result = replay(plant, Law(plant))
    for name, window in result.windows().items():
        assert np.all(result.rms(window) <= 2e-3), (name, result.rms(window))
    default = pm.load_model()
    assert replay(default, Law(default, coriolis=True)).rms()[0] > 0.02


def test_the_benchmark_replay_names_the_parameters_it_forwards_with_their_defaults() -> None:
    import inspect

    from puma_env.identification import replay as replays

    ours = inspect.signature(replay).parameters
    theirs = inspect.signature(replays.replay).parameters
    assert all(p.kind is not p.VAR_KEYWORD for p in ours.values()), list(ours)  # no **options to mistype
    assert {n: p.default for n, p in ours.items() if n != "log"} == {
        n: p.default for n, p in theirs.items() if n != "log"
    }
    plant = pm.load_model(plant="pumasim")
    short = replay(plant, Law(plant), duration=0.02, substeps=1, delay=1, fit_duration=0.01)
    log = load_log()
    same = replays.replay(plant, Law(plant), log, 0.02, substeps=1, delay=1, fit_duration=0.01)
    np.testing.assert_array_equal(short.q, same.q)
    assert short.fit_rows == same.fit_rows == 5


def test_plant_joints_are_the_fit_on_the_rise() -> None:
    joints, _ = fit_joints()
    for fitted, stored in (
        (joints.viscous, PUMASIM_JOINTS.viscous),
        (joints.coulomb, PUMASIM_JOINTS.coulomb),
        (joints.extra_inertia, PUMASIM_JOINTS.extra_inertia),
    ):
        np.testing.assert_allclose(stored, fitted, rtol=2e-3, atol=1e-3)
    log = load_log()
    rows = fit_rows(log)
    assert rows.max() + 1 < log.step_index + round(0.26 / log.control_period)  # the settling is held back


def test_pumasim_plant_options() -> None:
    plant = pm.load_model(plant=pm.Plant.PUMASIM)
    np.testing.assert_allclose(plant.dof_damping, PUMASIM_JOINTS.viscous)
    np.testing.assert_allclose(plant.dof_frictionloss, PUMASIM_JOINTS.coulomb)
    half = pm.load_model(plant="pumasim", friction_scale=0.5, payload=1.0)
    np.testing.assert_allclose(half.dof_damping, 0.5 * plant.dof_damping)
    assert half.body(pm.PAYLOAD_BODY).mass[0] == 1.0
    np.testing.assert_allclose(pm.joint_offsets(pm.load_model()), 0.0)
    lengths, offset = kin.puma_chain()
    np.testing.assert_allclose(pm.joint_offsets(plant), offset, atol=1e-15)
    np.testing.assert_allclose(pm.link_lengths(plant), lengths, atol=1e-15)


@pytest.mark.parametrize(
    ("options", "message"),
    [({"plant": "bogus"}, "plant must be one of ['default', 'pumasim'], got 'bogus'"),
     ({"plant": "pumasim", "link_lengths": (0.4, 0.4, 0.1)},
      "the pumasim plant has the PUMA 560's own geometry; link_lengths must be None, got (0.4, 0.4, 0.1)")],
)  # fmt: skip
def test_bad_plant_options_raise_with_the_value(options, message) -> None:
    with pytest.raises(ValueError, match=exactly(message)):
        pm.load_model(**options)


@pytest.mark.parametrize("plant", ["default", "pumasim"])
def test_env_observes_the_plants_own_tip(plant) -> None:
    env = gym.make("PumaTrack-v0", plant=plant, trajectory="circle").unwrapped
    _, info = env.reset(seed=0)
    assert np.linalg.norm(info["x"][:2] - info["x_desired"][:2]) < 5e-3  # starts on the path (IK of the plant)
    for _ in range(5):
        _, _, _, _, info = env.step(np.array([0.02, -0.01, 0.0]))
    data = mujoco.MjData(env.model)
    data.qpos[:] = info["q"]
    mujoco.mj_kinematics(env.model, data)  # mj_step leaves the site where the step began
    np.testing.assert_allclose(info["x"][:2], data.site(pm.TIP_SITE).xpos[[0, 2]], atol=1e-12)
    np.testing.assert_allclose(info["x"][2], env.data.qpos.sum(), atol=1e-12)


def test_env_rejects_an_unknown_plant() -> None:
    with pytest.raises(ValueError, match=exactly("plant must be one of ['default', 'pumasim'], got 'seed'")):
        gym.make("PumaTrack-v0", plant="seed")


def test_pumasim_scenario_runs_the_course_simulator() -> None:
    from train.evaluation.scenarios import SCENARIOS

    kwargs = SCENARIOS["pumasim"].make_kwargs()
    assert kwargs["plant"] == "pumasim"
    env = gym.make("PumaTrack-v0", **kwargs).unwrapped
    assert env.plant is pm.Plant.PUMASIM
    np.testing.assert_allclose(env.model.dof_damping, PUMASIM_JOINTS.viscous)


@pytest.mark.parametrize("extra_all", [False, True])
def test_the_fit_command_prints_each_joints_coefficients(extra_all, capsys) -> None:
    # Before: without --extra-all it stopped at joint 2 (IndexError); with it, link 3 read "± nan".
    from benchmarks.pumasim.__main__ import main

    main(["fit", *(["--extra-all"] if extra_all else [])])
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("  joint ")][:3]
    assert [line.split(":")[0] for line in lines] == ["  joint 1", "  joint 2", "  joint 3"]
    assert ("extra inertia 0 (at bound)" in lines[2]) is extra_all and "nan" not in "".join(lines)
    assert ("extra inertia" in lines[1]) is extra_all
