"""puma_env.kinematics against the seed's formulas (A1-A4), MuJoCo and finite differences."""

from __future__ import annotations

import re

import mujoco
import numpy as np
import pytest

from puma_env import kinematics as kin
from puma_env.model import TIP_SITE, joint_ranges, load_model

L1, L2, L3 = 0.4115, 0.4331, 0.16
Q_APPROACH = np.array([0.096, 0.967, -1.061])  # the lab's B2c configuration (elbow "down")


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def _random_q(rng: np.random.Generator, n: int, within_ranges: bool = False) -> np.ndarray:
    if within_ranges:
        ranges = joint_ranges()
        return rng.uniform(ranges[:, 0], ranges[:, 1], size=(n, 3))
    return rng.uniform(-np.pi, np.pi, size=(n, 3))


# --- the seed's formulas, written out as the seed writes them -----------------------------------


def _seed_a1(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s2, c2 = np.sin(q[1]), np.cos(q[1])
    s3, c3 = np.sin(q[2]), np.cos(q[2])
    t01 = np.array([[c1, -s1, 0, 0], [s1, c1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    t12 = np.array([[s2, c2, 0, L1], [-c2, s2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    t23 = np.array([[c3, -s3, 0, L2], [s3, c3, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    t3e = np.array([[1, 0, 0, L3], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    return t01, t12, t23, t3e


def _seed_0et(q: np.ndarray) -> np.ndarray:
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    c12, s12 = np.cos(q[0] + q[1]), np.sin(q[0] + q[1])
    c123, s123 = np.cos(q.sum()), np.sin(q.sum())
    return np.array(
        [
            [s123, c123, 0, c1 * L1 + s12 * L2 + s123 * L3],
            [-c123, s123, 0, s1 * L1 - c12 * L2 - c123 * L3],
            [0, 0, 1, 0],
            [0, 0, 0, 1],
        ]
    )


def _seed_f(q: np.ndarray) -> np.ndarray:
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    c12, s12 = np.cos(q[0] + q[1]), np.sin(q[0] + q[1])
    c123, s123 = np.cos(q.sum()), np.sin(q.sum())
    return np.array(
        [
            c1 * L1 + s12 * L2 + s123 * L3,
            s1 * L1 - c12 * L2 - c123 * L3,
            q[0] + q[1] + q[2] - np.pi / 2,
        ]
    )


def _seed_j(q: np.ndarray) -> np.ndarray:
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    c12, s12 = np.cos(q[0] + q[1]), np.sin(q[0] + q[1])
    c123, s123 = np.cos(q.sum()), np.sin(q.sum())
    return np.array(
        [
            [-s1 * L1 + c12 * L2 + c123 * L3, c12 * L2 + c123 * L3, c123 * L3],
            [c1 * L1 + s12 * L2 + s123 * L3, s12 * L2 + s123 * L3, s123 * L3],
            [1, 1, 1],
        ]
    )


def test_seed_a1_matrices_and_product() -> None:
    qs = _random_q(np.random.default_rng(1), 25)
    batch = kin.dh_transforms(qs)
    for i, q in enumerate(qs):
        seed = _seed_a1(q)
        for mine, theirs in zip(kin.dh_transforms(q), seed, strict=True):
            np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-12)
        for mine_batch, theirs in zip(batch, seed, strict=True):
            np.testing.assert_allclose(mine_batch[i], theirs, rtol=0, atol=1e-12)
        # The seed's closed-form 0_E T is the product of its four matrices, and base_to_tool is both.
        np.testing.assert_allclose(seed[0] @ seed[1] @ seed[2] @ seed[3], _seed_0et(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(kin.base_to_tool(q), _seed_0et(q), rtol=0, atol=1e-12)
    assert kin.base_to_tool(qs).shape == (25, 4, 4)


def test_seed_a2_a3_formulas() -> None:
    qs = _random_q(np.random.default_rng(2), 25)
    for q in qs:
        np.testing.assert_allclose(kin.forward_dh(q), _seed_f(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(kin.jacobian_dh(q), _seed_j(q), rtol=0, atol=1e-12)
        # F's (x, y) is the translation of 0_E T.
        np.testing.assert_allclose(kin.forward_dh(q)[:2], _seed_0et(q)[:2, 3], rtol=0, atol=1e-12)


def test_task_frame_is_the_dh_frame_with_y_flipped() -> None:
    qs = _random_q(np.random.default_rng(3), 25)
    flip = np.diag([1.0, -1.0, 1.0])
    np.testing.assert_allclose(kin.forward(qs), kin.forward_dh(qs) @ flip + [0, 0, np.pi / 2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(kin.jacobian(qs), flip @ kin.jacobian_dh(qs), rtol=0, atol=1e-12)
    # At q = 0 the upper arm is horizontal and forearm and tool point up.
    np.testing.assert_allclose(kin.forward(np.zeros(3)), [L1, L2 + L3, 0.0], rtol=0, atol=1e-15)


# --- MuJoCo -------------------------------------------------------------------------------------


def test_forward_and_jacobian_match_mujoco() -> None:
    model = load_model()
    data = mujoco.MjData(model)
    site = model.site(TIP_SITE).id
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    qs = _random_q(np.random.default_rng(4), 120, within_ranges=True)
    for q in qs:
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        pos = data.site_xpos[site]
        z_axis = data.site_xmat[site].reshape(3, 3)[:, 2]
        mj_pose = np.array([pos[0], pos[2], np.arctan2(z_axis[0], z_axis[2])])
        pose = kin.forward(q)
        # The same maths as MuJoCo's: 4.4e-16 m apart at most over these 120 configurations.
        np.testing.assert_allclose(pose[:2], mj_pose[:2], rtol=0, atol=1e-12)
        assert abs(_wrap(pose[2] - mj_pose[2])) < 1e-12
        assert abs(pos[1]) < 1e-12  # the arm stays in the world x-z plane
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        mj_jac = np.stack([jacp[0], jacp[2], jacr[1]])
        np.testing.assert_allclose(kin.jacobian(q), mj_jac, rtol=0, atol=1e-12)


# --- derivatives --------------------------------------------------------------------------------


def test_jacobian_matches_central_differences() -> None:
    h = 1e-6
    for q in _random_q(np.random.default_rng(5), 30):
        numeric = np.stack([(kin.forward(q + h * e) - kin.forward(q - h * e)) / (2 * h) for e in np.eye(3)], axis=-1)
        np.testing.assert_allclose(kin.jacobian(q), numeric, rtol=0, atol=1e-8)


def test_jacobian_dot_matches_central_differences() -> None:
    rng = np.random.default_rng(6)
    h = 1e-6
    for q in _random_q(rng, 30):
        dq = rng.uniform(-3.0, 3.0, size=3)
        numeric = (kin.jacobian(q + dq * h) - kin.jacobian(q - dq * h)) / (2 * h)
        np.testing.assert_allclose(kin.jacobian_dot(q, dq), numeric, rtol=0, atol=5e-9)  # 3.1e-10 here
    # A resting arm has no J-dot.
    np.testing.assert_array_equal(kin.jacobian_dot(Q_APPROACH, np.zeros(3)), np.zeros((3, 3)))


# --- inverse kinematics -------------------------------------------------------------------------


def test_inverse_round_trip_on_both_branches() -> None:
    qs = _random_q(np.random.default_rng(7), 150, within_ranges=True)
    targets = kin.forward(qs)
    for elbow in ("down", "up"):
        solutions = kin.inverse(targets, elbow=elbow)
        reached = kin.forward(solutions)
        np.testing.assert_allclose(reached[:, :2], targets[:, :2], rtol=0, atol=1e-12)  # 4.4e-16 m here
        np.testing.assert_allclose(_wrap(reached[:, 2] - targets[:, 2]), 0.0, rtol=0, atol=1e-12)
        # "down" has the elbow angle q2 below pi/2, "up" above (mod 2 pi).
        q2 = _wrap(solutions[:, 1] - np.pi / 2)
        assert np.all(q2 <= 1e-9) if elbow == "down" else np.all(q2 >= -1e-9)
    # Each original configuration comes back on its own branch as itself, not a turn away: the
    # joint ranges lie in [-pi, pi), and q1 + 2 pi (pushed into q3) would leave them.
    down = _wrap(qs[:, 1] - np.pi / 2) < 0
    for elbow, mask in (("down", down), ("up", ~down)):
        assert mask.any()
        back = kin.inverse(targets[mask], elbow=elbow)
        np.testing.assert_allclose(back - qs[mask], 0.0, rtol=0, atol=1e-12)  # 6.2e-15 here


def test_inverse_of_the_lab_approach_configuration() -> None:
    pose = kin.forward(Q_APPROACH)
    # The WS 2020/21 sheet: the approach configuration lands at (0.788, 0.331), next to the C1 start.
    np.testing.assert_allclose(pose[:2], [0.788, 0.331], atol=1e-3)
    np.testing.assert_allclose(kin.inverse(pose, elbow="down"), Q_APPROACH, rtol=0, atol=1e-12)
    assert kin.inverse(pose, elbow="up")[1] > np.pi / 2


def _out_of_reach_mm(target: np.ndarray) -> float:
    """Distance [mm] of the target's wrist centre from the annulus the first two links reach."""
    x, y, alpha = target
    r = np.hypot(x - L3 * np.sin(alpha), y - L3 * np.cos(alpha))
    return 1e3 * max(r - (L1 + L2), abs(L1 - L2) - r, 0.0)


@pytest.mark.parametrize(
    "target",
    [
        (1.2, 0.3, 0.2),  # beyond the outer radius
        (0.0, -1.1, np.pi),  # straight down, beyond reach
        (0.005, 0.16, 0.0),  # wrist at 5 mm from the shoulder, inside the inner radius 21.6 mm
    ],
)
def test_out_of_reach_names_the_millimetres(target: tuple[float, float, float]) -> None:
    target_arr = np.array(target)
    expected = _out_of_reach_mm(target_arr)
    assert expected > 1.0
    for elbow in ("down", "up"):
        with pytest.raises(ValueError, match=re.escape(f"out of reach by {expected:.3f} mm")):
            kin.inverse(target_arr, elbow=elbow)


def test_out_of_reach_in_a_batch_names_the_worst() -> None:
    reachable = kin.forward(Q_APPROACH)
    far = np.array([L1 + L2 + 0.0123, L3, 0.0])  # wrist at (L1 + L2 + 12.3 mm, 0)
    farther = np.array([0.0, L1 + L2 + L3 + 0.0456, 0.0])  # straight up, 45.6 mm too far
    with pytest.raises(ValueError, match=re.escape("out of reach by 45.600 mm")):
        kin.inverse(np.stack([reachable, far, farther]))
    with pytest.raises(ValueError, match=re.escape("out of reach by 12.300 mm")):
        kin.inverse(np.stack([reachable, far]))


def test_out_of_reach_path_message_stays_short() -> None:
    # docs/provenance.md: with the flange only (L3 = 0.055) the C1 circle with upright tool is out of
    # reach by about 24 mm. The message names the worst point, not the whole path.
    beta = np.linspace(0.0, 2 * np.pi, 3601)
    circle = np.stack([0.6 + 0.2 * np.cos(beta), 0.35 + 0.2 * np.sin(beta), np.zeros_like(beta)], axis=-1)
    short = (L1, L2, 0.055)
    wrist = circle[:, :2] - [0.0, 0.055]
    worst = int(np.argmax(np.hypot(*wrist.T)))
    expected = 1e3 * (np.hypot(*wrist[worst]) - (L1 + L2))
    assert 23.0 < expected < 25.0
    with pytest.raises(ValueError, match=re.escape(f"out of reach by {expected:.3f} mm")) as err:
        kin.inverse(circle, lengths=short)
    message = str(err.value)
    assert len(message) < 300, message
    assert f"batch index ({worst},)" in message


def test_inverse_rejects_an_unknown_branch() -> None:
    with pytest.raises(ValueError, match="'sideways'"):
        kin.inverse(kin.forward(Q_APPROACH), elbow="sideways")  # type: ignore[arg-type]


# --- singularities (A4) -------------------------------------------------------------------------


def test_seed_a4_verdicts() -> None:
    assert kin.classify((0.0, 0.0, 0.0)) is kin.Singularity.REGULAR
    assert kin.classify((np.pi / 2, -np.pi / 2, 0.0)) is kin.Singularity.SINGULAR
    assert kin.classify((0.0, np.pi / 2, 0.01)) is kin.Singularity.NEAR_SINGULAR
    near = kin.min_singular_value((0.0, np.pi / 2, 0.01))
    assert kin.SINGULAR_SIGMA < near < kin.NEAR_SINGULAR_SIGMA


def test_full_jacobian_determinant() -> None:
    # det J = L1 L2 cos q2 everywhere, so the full 3x3 J is singular at the last two A4 configurations.
    qs = _random_q(np.random.default_rng(8), 50)
    np.testing.assert_allclose(np.linalg.det(kin.jacobian(qs)), L1 * L2 * np.cos(qs[:, 1]), atol=1e-12)
    for q in ((np.pi / 2, -np.pi / 2, 0.0), (0.0, np.pi / 2, 0.01)):
        assert abs(np.linalg.det(kin.jacobian(q))) < 1e-12
    assert abs(np.linalg.det(kin.jacobian((0.0, 0.0, 0.0)))) == pytest.approx(L1 * L2)


def test_manipulability_and_condition_number() -> None:
    qs = _random_q(np.random.default_rng(9), 20)
    jt = kin.jacobian(qs)[:, :2, :]
    yoshikawa = np.sqrt(np.linalg.det(jt @ np.swapaxes(jt, -1, -2)))
    np.testing.assert_allclose(kin.manipulability(qs), yoshikawa, rtol=1e-9)
    np.testing.assert_allclose(kin.condition_number(qs), np.linalg.cond(jt), rtol=1e-9)
    assert isinstance(kin.manipulability(qs[0]), float)
    assert kin.manipulability((np.pi / 2, -np.pi / 2, 0.0)) < 1e-12
    assert kin.condition_number((np.pi / 2, -np.pi / 2, 0.0)) > 1e12


# --- batches and input validation ---------------------------------------------------------------


def test_batches_match_single_configurations() -> None:
    rng = np.random.default_rng(10)
    qs = _random_q(rng, 12, within_ranges=True).reshape(3, 4, 3)
    dqs = rng.uniform(-2.0, 2.0, size=(3, 4, 3))
    poses = kin.forward(qs)
    jacs = kin.jacobian(qs)
    jdots = kin.jacobian_dot(qs, dqs)
    inv = kin.inverse(poses, elbow="up")
    assert poses.shape == (3, 4, 3)
    assert jacs.shape == jdots.shape == (3, 4, 3, 3)
    assert inv.shape == (3, 4, 3)
    for idx in np.ndindex(3, 4):
        np.testing.assert_allclose(poses[idx], kin.forward(qs[idx]), rtol=0, atol=1e-15)
        np.testing.assert_allclose(jacs[idx], kin.jacobian(qs[idx]), rtol=0, atol=1e-15)
        np.testing.assert_allclose(jdots[idx], kin.jacobian_dot(qs[idx], dqs[idx]), rtol=0, atol=1e-15)
        np.testing.assert_allclose(inv[idx], kin.inverse(poses[idx], elbow="up"), rtol=0, atol=1e-15)
    # One velocity broadcasts over a batch of configurations.
    np.testing.assert_allclose(
        kin.jacobian_dot(qs, dqs[0, 0]), kin.jacobian_dot(qs, np.broadcast_to(dqs[0, 0], qs.shape))
    )


def test_each_row_of_a_batch_has_the_digits_of_a_batch_of_one() -> None:
    """Env i of the vector env equals a single env to 1e-12 over whole closed-loop episodes, so the
    env's and the controllers' kinematics must give a row of a batch of 64 exactly what they give
    it alone (sums row by row: a BLAS product reorders them with the batch size)."""
    rng = np.random.default_rng(11)
    q, dq = _random_q(rng, 64, within_ranges=True), rng.uniform(-2.0, 2.0, size=(64, 3))
    batch = (*kin.forward_and_velocity(q, dq), *kin.forward_jacobian_and_jdot_dq(q, dq))
    for i in range(64):
        for one_q, one_dq, row in ((q[i : i + 1], dq[i : i + 1], 0), (q[i], dq[i], ...)):
            alone = (*kin.forward_and_velocity(one_q, one_dq), *kin.forward_jacobian_and_jdot_dq(one_q, one_dq))
            for got, want in zip(alone, batch, strict=True):
                assert np.array_equal(got[row], want[i])


def test_one_pass_functions_equal_the_separate_ones() -> None:
    """``forward_jacobian_and_jdot_dq`` and ``forward_and_velocity`` share the sines and cosines of
    one pass: the same numbers as ``forward`` and ``jacobian``, bit for bit, and J-dot dq as
    ``jacobian_dot(q, dq) @ dq`` (checked against finite differences above) to rounding."""
    rng = np.random.default_rng(11)
    qs, dqs = _random_q(rng, 8), rng.uniform(-2.0, 2.0, size=(8, 3))
    x, jac, jdot_dq = kin.forward_jacobian_and_jdot_dq(qs, dqs)
    np.testing.assert_array_equal(x, kin.forward(qs))
    np.testing.assert_array_equal(jac, kin.jacobian(qs))
    expected = (kin.jacobian_dot(qs, dqs) @ dqs[..., None])[..., 0]
    np.testing.assert_allclose(jdot_dq, expected, rtol=1e-12, atol=1e-12)
    assert np.abs(expected).max() > 1.0  # the velocities are large enough to test the terms
    pose, velocity = kin.forward_and_velocity(qs, dqs)
    np.testing.assert_array_equal(pose, x)
    np.testing.assert_allclose(velocity, (jac @ dqs[..., None])[..., 0], rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    "function", [kin.forward, kin.jacobian, kin.forward_dh, kin.jacobian_dh, kin.dh_transforms, kin.classify]
)
@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros((3, 2)), 0.5])
def test_wrong_shape_names_the_shape(function, bad) -> None:
    with pytest.raises(ValueError, match=re.escape(f"got shape {np.shape(bad)}")):
        function(bad)


@pytest.mark.parametrize("function", [kin.forward, kin.jacobian, kin.inverse, kin.classify])
def test_non_finite_input_is_rejected(function) -> None:
    with pytest.raises(ValueError, match=r"finite.*nan"):
        function(np.array([0.1, np.nan, 0.2]))
    with pytest.raises(ValueError, match=r"finite.*inf"):
        function(np.array([0.1, np.inf, 0.2]))


def test_jacobian_dot_validates_both_arguments() -> None:
    with pytest.raises(ValueError, match=r"dq must have shape .*got shape \(4,\)"):
        kin.jacobian_dot(Q_APPROACH, np.zeros(4))
    with pytest.raises(ValueError, match=r"dq must be finite.*nan"):
        kin.jacobian_dot(Q_APPROACH, np.array([np.nan, 0.0, 0.0]))


def test_classify_takes_one_configuration() -> None:
    with pytest.raises(ValueError, match=re.escape("got shape (2, 3)")):
        kin.classify(np.zeros((2, 3)))


@pytest.mark.parametrize(
    "bad", [(0.4, 0.4), (0.4, -0.4, 0.16), (0.4, float("nan"), 0.16), [0.4, -0.4, 0.16], np.array([0.4, np.inf, 0.16])]
)
def test_bad_link_lengths_raise(bad):
    with pytest.raises(ValueError, match=r"lengths must be three finite link lengths >= 0 \[m\]"):
        kin.forward(np.zeros(3), lengths=bad)


def test_the_c4_circle_keeps_det_j_away_from_zero() -> None:
    """docs/provenance.md: on the lab's elbow-down branch the C1/C4 circle keeps |det J| =
    L1 L2 |cos q2| >= 0.066, away from the singular q2 = +-pi/2."""
    beta = np.linspace(0.0, 2 * np.pi, 3601)
    circle = np.stack([0.6 + 0.2 * np.cos(beta), 0.35 + 0.2 * np.sin(beta), np.zeros_like(beta)], axis=-1)
    q = kin.inverse(circle, elbow="down")
    det = np.linalg.det(kin.jacobian(q))
    np.testing.assert_allclose(np.abs(det), L1 * L2 * np.abs(np.cos(q[:, 1])), rtol=1e-9)
    assert np.abs(det).min() >= 0.066
