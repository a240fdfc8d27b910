"""The MuJoCo plant against the seed, the course simulator's puma560.prm rows and puma_env.provenance."""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
from messages import exactly

from puma_env import kinematics as kin
from puma_env import model as pm
from puma_env import provenance, puma560

G = 9.81
Q_APPROACH = np.array([0.096, 0.967, -1.061])  # B2c's goal q_d


def _forward(model: mujoco.MjModel, q: np.ndarray) -> mujoco.MjData:
    data = mujoco.MjData(model)
    data.qpos[:] = q
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    return data


def _tip_xz(model: mujoco.MjModel, q: np.ndarray) -> np.ndarray:
    return _forward(model, q).site(pm.TIP_SITE).xpos[[0, 2]].copy()


def _gravity_torque(model: mujoco.MjModel, q: np.ndarray) -> np.ndarray:
    """qfrc_bias at zero velocity: the torque that holds the arm still against gravity."""
    return _forward(model, q).qfrc_bias.copy()


# --- the hand computation -----------------------------------------------------------------------

# The course simulator's puma560.prm rows: masses [kg] and the centre of mass along each planar link [m].
M_UPPER, C_UPPER = 17.40, 0.068  # PUMA link 2
M_FORE = 6.04 + 0.82  # PUMA links 3 and 4; link 4's com sits at the wrist, 0.4331 m from the elbow
C_FORE = (6.04 * 0.143 + 0.82 * 0.4331) / M_FORE
M_WRIST = 0.34 + 0.09 + 0.20  # PUMA links 5, 6 and the gripper (com 0.06 + 0.05 beyond the wrist)
C_WRIST = (0.34 * 0.0 + 0.09 * 0.032 + 0.20 * (0.06 + 0.05)) / M_WRIST
L1, L2, L3 = 0.4115, 0.4331, 0.16


def _hand_gravity_torque(
    q: np.ndarray,
    masses: tuple[float, float, float] = (M_UPPER, M_FORE, M_WRIST),
    coms: tuple[float, float, float] = (C_UPPER, C_FORE, C_WRIST),
    payload: float = 0.0,
) -> np.ndarray:
    """dV/dq of V = g sum(m_i h_i), h_i the height of com i (task y = world z).

    h_upper = -c1 sin q1
    h_fore  = -L1 sin q1 + c2 cos q12
    h_wrist = -L1 sin q1 + L2 cos q12 + c3 cos q123
    h_tip   = -L1 sin q1 + L2 cos q12 + L3 cos q123   (the payload)
    """
    m1, m2, m3 = masses
    c1, c2, c3 = coms
    q1, q12, q123 = q[0], q[0] + q[1], q.sum()
    dh_upper = np.array([-c1 * np.cos(q1), 0.0, 0.0])
    dh_fore = np.array([-L1 * np.cos(q1) - c2 * np.sin(q12), -c2 * np.sin(q12), 0.0])
    dh_wrist = np.array(
        [
            -L1 * np.cos(q1) - L2 * np.sin(q12) - c3 * np.sin(q123),
            -L2 * np.sin(q12) - c3 * np.sin(q123),
            -c3 * np.sin(q123),
        ]
    )
    dh_tip = np.array(
        [
            -L1 * np.cos(q1) - L2 * np.sin(q12) - L3 * np.sin(q123),
            -L2 * np.sin(q12) - L3 * np.sin(q123),
            -L3 * np.sin(q123),
        ]
    )
    return G * (m1 * dh_upper + m2 * dh_fore + m3 * dh_wrist + payload * dh_tip)


# The XML writes the centres of mass and inertias to six decimals: half a unit of the last one.
XML_ROUNDING = 5e-7
# The hand computation against MuJoCo's gravity torque: they agree to 1.6e-6 (relative; the XML's
# rounded centres of mass), so 2e-5 (over ten times that) fails a lumped mass or com off by 0.01 %.
GRAVITY_RTOL = 2e-5


def test_compiled_links_are_the_hand_lumping_of_the_prm_rows() -> None:
    model = pm.load_model()
    masses = [model.body(b).mass[0] for b in ("upper_arm", "forearm", "wrist")]
    # Each com on its link's axis: x for the upper arm, z for the forearm and the wrist.
    coms = [model.body("upper_arm").ipos[0], model.body("forearm").ipos[2], model.body("wrist").ipos[2]]
    np.testing.assert_allclose(masses, [M_UPPER, M_FORE, M_WRIST], rtol=0, atol=1e-12)
    np.testing.assert_allclose(coms, [C_UPPER, C_FORE, C_WRIST], rtol=0, atol=XML_ROUNDING)


@pytest.mark.parametrize("q", [np.zeros(3), Q_APPROACH, np.array([-0.7, 1.9, 0.8])])
def test_gravity_torque_matches_the_hand_computation(q: np.ndarray) -> None:
    mine = _gravity_torque(pm.load_model(), q)
    hand = _hand_gravity_torque(q)
    np.testing.assert_allclose(mine, hand, rtol=GRAVITY_RTOL, atol=1e-9)
    if not q.any():
        # q = 0: only the shoulder carries the horizontal upper arm, g (m1 c1 + (m2 + m3) L1): exact.
        assert mine[0] == pytest.approx(-G * (M_UPPER * C_UPPER + (M_FORE + M_WRIST) * L1), rel=1e-12)


# --- the seed's and the course files' numbers -----------------------------------------------------


def test_torque_limits_are_the_seed_table_1_values() -> None:
    # Seed Table 1, PUMA joints 2, 3, 5.
    np.testing.assert_array_equal(pm.torque_limits(), [156.4, 89.4, 20.1])
    model = pm.load_model()
    np.testing.assert_array_equal(model.actuator_ctrlrange, [[-156.4, 156.4], [-89.4, 89.4], [-20.1, 20.1]])
    assert model.actuator_ctrllimited.all()
    # Each motor drives its own joint, one to one.
    np.testing.assert_array_equal(model.actuator_trnid[:, 0], [model.joint(n).id for n in pm.JOINT_NAMES])
    np.testing.assert_array_equal(model.actuator_gear[:, 0], 1.0)
    # A fresh copy: callers cannot change the plant's limits by accident.
    limits = pm.torque_limits(model)
    limits[:] = 0.0
    np.testing.assert_array_equal(pm.torque_limits(model), [156.4, 89.4, 20.1])


def test_link_lengths_and_tip_at_zero() -> None:
    assert pm.link_lengths() == pm.default_link_lengths() == (0.4115, 0.4331, 0.16)
    np.testing.assert_allclose(_tip_xz(pm.load_model(), np.zeros(3)), [0.4115, 0.4331 + 0.16], atol=1e-12)


def test_physics_options() -> None:
    model = pm.load_model()
    assert model.opt.timestep == 0.001
    np.testing.assert_array_equal(model.opt.gravity, [0.0, 0.0, -9.81])
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.nq == model.nv == model.nu == 3
    assert [model.joint(i).name for i in range(model.njnt)] == list(pm.JOINT_NAMES)
    np.testing.assert_array_equal(model.jnt_type, mujoco.mjtJoint.mjJNT_HINGE)
    np.testing.assert_array_equal(model.jnt_axis, [[0.0, 1.0, 0.0]] * 3)


def test_no_geom_collides() -> None:
    model = pm.load_model()
    contype, conaffinity = model.geom_contype, model.geom_conaffinity
    pairs = (contype[:, None] & conaffinity[None, :]) | (conaffinity[:, None] & contype[None, :])
    assert not pairs.any()
    assert model.npair == 0
    rng = np.random.default_rng(0)
    ranges = pm.joint_ranges(model)
    for q in rng.uniform(ranges[:, 0], ranges[:, 1], size=(20, 3)):
        assert _forward(model, q).ncon == 0


def _seed_b1_spline(t: np.ndarray) -> np.ndarray:
    """The seed's B1 table: joint 1 coefficients a_1k (0-2.5 s) and a_2k (2.5-5 s), joint 2 b_1k, b_2k."""
    pi = np.pi
    a1, a2 = (0, 0, -10 * pi / 125, 2 * pi / 125), (-pi / 4, -pi / 10, -5 * pi / 125, 2 * pi / 125)
    b1, b2 = (0, 0, 30 * pi / 125, -8 * pi / 125), (pi / 2, 0, -15 * pi / 125, 4 * pi / 125)
    first = t < 2.5
    tau = np.where(first, t, t - 2.5)
    powers = np.stack([tau**0, tau, tau**2, tau**3], axis=-1)
    q1 = np.where(first, powers @ a1, powers @ a2)
    q2 = np.where(first, powers @ b1, powers @ b2)
    return np.stack([q1, q2, np.zeros_like(t)], axis=-1)


def test_joint_ranges_hold_the_lab_configurations_with_margin() -> None:
    margin = 0.3
    ranges = pm.joint_ranges()
    q_a, q_b, q_c = (0.0, 0.0, 0.0), (-np.pi / 4, np.pi / 2, 0.0), (-np.pi / 2, np.pi / 4, 0.0)  # B1
    spline = _seed_b1_spline(np.linspace(0.0, 5.0, 501))
    np.testing.assert_allclose(spline[[0, 250, -1]], [q_a, q_b, q_c], atol=1e-12)
    # The joint box the C4 circles sweep on the lab's branch, to two decimals (circle_q recomputes it).
    c4_low, c4_high = (-0.14, -0.51, -1.11), (0.94, 1.19, -0.09)
    # C1/C4 path recomputed: centre (0.6, 0.35), radius 0.2, tool upright, the lab's elbow branch.
    beta = np.linspace(0.0, 2 * np.pi, 361)
    circle = np.stack([0.6 + 0.2 * np.cos(beta), 0.35 + 0.2 * np.sin(beta), np.zeros_like(beta)], axis=-1)
    circle_q = kin.inverse(circle, elbow="down")
    configurations = np.vstack([spline, Q_APPROACH, c4_low, c4_high, circle_q])
    assert np.all(configurations >= ranges[:, 0] + margin), configurations.min(axis=0) - ranges[:, 0]
    assert np.all(configurations <= ranges[:, 1] - margin), ranges[:, 1] - configurations.max(axis=0)
    # The recomputed circle lies inside that box (to its two decimals).
    assert np.all(circle_q.min(axis=0) >= np.array(c4_low) - 0.01)
    assert np.all(circle_q.max(axis=0) <= np.array(c4_high) + 0.01)


# --- the XML against provenance.py --------------------------------------------------------------


def test_inertial_numbers_are_the_lumped_links() -> None:
    model = pm.load_model()
    for index, (body, link) in enumerate(
        zip(("upper_arm", "forearm", "wrist"), provenance.lumped_links(), strict=True)
    ):
        b = model.body(body)
        assert b.mass[0] == pytest.approx(link.mass, abs=1e-12)
        along_axis = [link.com, 0.0, 0.0] if index == 0 else [0.0, 0.0, link.com]
        np.testing.assert_allclose(b.ipos, along_axis, rtol=0, atol=XML_ROUNDING)
        np.testing.assert_allclose(b.iquat, [1.0, 0.0, 0.0, 0.0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.inertia, provenance.diaginertia(index, link), rtol=0, atol=XML_ROUNDING)
    assert model.body(pm.PAYLOAD_BODY).mass[0] == 0.0


def test_lumping_keeps_the_inertias_physical() -> None:
    forearm = provenance.lumped_links()[1]
    # The raw sums break the triangle inequality for PUMA link 3; the fix raises only "along".
    raw_along = sum(p.along for p in provenance.FOREARM)
    assert raw_along + forearm.across < forearm.axis
    assert forearm.along == pytest.approx(forearm.axis - forearm.across)
    for link in provenance.lumped_links():
        a, b, c = link.along, link.axis, link.across
        assert a + b >= c - 1e-12 and b + c >= a - 1e-12 and a + c >= b - 1e-12


def test_joint_friction_and_armature_are_the_tables() -> None:
    model = pm.load_model()
    np.testing.assert_allclose(model.dof_armature, provenance.MOTOR_INERTIA, rtol=0, atol=1e-12)
    np.testing.assert_allclose(model.dof_damping, provenance.VISCOUS, rtol=0, atol=1e-12)
    np.testing.assert_allclose(model.dof_frictionloss, provenance.COULOMB, rtol=0, atol=1e-12)
    viscous, coulomb = pm.nominal_friction(model)
    np.testing.assert_array_equal(viscous, provenance.VISCOUS)
    np.testing.assert_array_equal(coulomb, provenance.COULOMB)
    np.testing.assert_array_equal(pm.torque_limits(model), provenance.TORQUE_LIMITS)


def test_the_parts_are_the_puma560_rows_laid_along_their_links_as_the_docs_table_shows() -> None:
    """provenance builds its parts from puma560's one transcription of the prm rows, and
    docs/provenance.md's table of the parts shows the same numbers."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "provenance.md").read_text(encoding="utf-8")
    table = {}
    for line in text.splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) == 7 and (cells[0].startswith("PUMA link") or cells[0] == "gripper"):
            table[cells[0].lower()] = [float(re.match(r"[0-9.]+", cell).group()) for cell in cells[1:6]]
    parts = [part for link in provenance.LINK_PARTS for part in link]
    assert table == {p.name: [p.mass, p.com, p.along, p.axis, p.across] for p in parts}
    for part, row in zip(parts, [*(puma560.LINKS[j] for j in range(2, 7)), puma560.GRIPPER], strict=True):
        assert part.mass == row.mass and sorted((part.along, part.axis, part.across)) == sorted(row.inertia)


def test_the_lumped_forearm_has_the_one_inertia_fix_of_puma560() -> None:
    forearm = provenance.lumped_links()[1]
    raw = (sum(p.along for p in provenance.FOREARM), forearm.across, forearm.axis)
    assert [forearm.along, forearm.across, forearm.axis] == puma560.physical_inertia(raw)
    assert puma560.physical_inertia(puma560.LINKS[3].inertia) == [0.192, 0.212 - 0.192, 0.212]  # per link: Iyy


# --- load_model's options -----------------------------------------------------------------------


@pytest.mark.parametrize("payload", [0.5, 2.5])
def test_payload_adds_its_mass_and_gravity(payload: float) -> None:
    nominal, loaded = pm.load_model(), pm.load_model(payload=payload)
    assert loaded.body_mass.sum() - nominal.body_mass.sum() == pytest.approx(payload, abs=1e-12)
    np.testing.assert_allclose(loaded.body(pm.PAYLOAD_BODY).ipos, 0.0, atol=1e-12)
    for q in (np.zeros(3), Q_APPROACH):
        shift = _gravity_torque(loaded, q) - _gravity_torque(nominal, q)
        expected = _hand_gravity_torque(q, masses=(0.0, 0.0, 0.0), payload=payload)
        np.testing.assert_allclose(shift, expected, rtol=1e-12, atol=1e-12)  # a point mass: exact to rounding
        np.testing.assert_allclose(
            _gravity_torque(loaded, q), _hand_gravity_torque(q, payload=payload), rtol=GRAVITY_RTOL, atol=1e-9
        )


def test_set_payload_equals_the_load_option() -> None:
    model = pm.load_model()
    pm.set_payload(model, 1.5)
    reference = pm.load_model(payload=1.5)
    assert model.body(pm.PAYLOAD_BODY).mass[0] == 1.5
    np.testing.assert_allclose(
        _gravity_torque(model, Q_APPROACH), _gravity_torque(reference, Q_APPROACH), rtol=0, atol=1e-9
    )
    with pytest.raises(ValueError, match=exactly("payload must be a finite number >= 0, got -1.0")):
        pm.set_payload(model, -1.0)


@pytest.mark.parametrize("scale", [0.0, 0.5, 1.5])
def test_friction_scale(scale: float) -> None:
    model = pm.load_model(friction_scale=scale)
    np.testing.assert_allclose(model.dof_damping, scale * np.array(provenance.VISCOUS), rtol=1e-12)
    np.testing.assert_allclose(model.dof_frictionloss, scale * np.array(provenance.COULOMB), rtol=1e-12)
    if scale == 0.0:
        # No friction at all: a released arm at rest accelerates exactly as M^-1 (-bias) says.
        data = _forward(model, Q_APPROACH)
        assert data.nefc == 0
        full = np.zeros((3, 3))
        mujoco.mj_fullM(model, data, full)
        np.testing.assert_allclose(data.qacc, np.linalg.solve(full, -data.qfrc_bias), rtol=1e-9)


def test_link_lengths_option_moves_the_tip() -> None:
    lengths = (0.5, 0.3, 0.1)
    model = pm.load_model(link_lengths=lengths)
    assert pm.link_lengths(model) == pytest.approx(lengths)
    np.testing.assert_allclose(_tip_xz(model, np.zeros(3)), [0.5, 0.4], atol=1e-12)
    np.testing.assert_allclose(_tip_xz(model, Q_APPROACH), kin.forward(Q_APPROACH, lengths)[:2], atol=1e-12)
    # The payload follows the tip.
    loaded = pm.load_model(link_lengths=lengths, payload=1.0)
    np.testing.assert_allclose(
        _forward(loaded, Q_APPROACH).body(pm.PAYLOAD_BODY).xpos,
        _forward(loaded, Q_APPROACH).site(pm.TIP_SITE).xpos,
        atol=1e-12,
    )


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"payload": -0.5}, "payload must be a finite number >= 0, got -0.5"),
        ({"payload": float("nan")}, "payload must be a finite number >= 0, got nan"),
        ({"friction_scale": -1.0}, "friction_scale must be a finite number >= 0, got -1.0"),
        ({"friction_scale": float("inf")}, "friction_scale must be a finite number >= 0, got inf"),
        ({"link_lengths": (0.4, 0.4)}, "link_lengths must be three finite lengths > 0 [m], got (0.4, 0.4)"),
        ({"link_lengths": (0.4, -0.4, 0.1)}, "link_lengths must be three finite lengths > 0 [m], got (0.4, -0.4, 0.1)"),
        (
            {"link_lengths": (0.4, float("nan"), 0.1)},
            "link_lengths must be three finite lengths > 0 [m], got (0.4, nan, 0.1)",
        ),
        # Before: NumPy's "could not convert string to float: 'pumasim'", naming no argument.
        (
            {"link_lengths": "pumasim"},
            "link_lengths must be three finite lengths > 0 [m], got 'pumasim'; a plant by name is "
            "load_model(plant='pumasim') (PumaTrack-v0's plant='pumasim')",
        ),
        ({"link_lengths": (0.4, "x", 0.1)}, "link_lengths must be three finite lengths > 0 [m], got (0.4, 'x', 0.1)"),
        ({"path_points": np.zeros((4, 3))}, "path_points must be a finite (n, 2) array, got shape (4, 3)"),
    ],
)
def test_bad_options_raise_with_the_value(options: dict, message: str) -> None:
    with pytest.raises(ValueError, match=exactly(message)):
        pm.load_model(**options)


def test_path_points_are_massless_decorations() -> None:
    points = np.array([[0.7, 0.35], [0.6, 0.55], [0.4, 0.35]])
    nominal, drawn = pm.load_model(), pm.load_model(path_points=points)
    assert drawn.ngeom == nominal.ngeom + 3
    assert drawn.body_mass.sum() == pytest.approx(nominal.body_mass.sum())
    path = [i for i in range(drawn.ngeom) if drawn.geom_bodyid[i] == 0 and not drawn.geom(i).name]
    np.testing.assert_allclose(drawn.geom_pos[path][:, [0, 2]], points)
    assert not drawn.geom_contype[path].any() and not drawn.geom_conaffinity[path].any()


# --- the frames picture -------------------------------------------------------------------------


def test_draw_frames_writes_a_png(tmp_path) -> None:
    pytest.importorskip("matplotlib")
    from puma_env.drawing import draw_frames

    path = draw_frames(tmp_path / "frames.png")
    assert path == tmp_path / "frames.png"
    data = path.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10_000
    assert [p.name for p in tmp_path.iterdir()] == ["frames.png"]  # no temporary file left behind
