"""Every trajectory preset: continuity, scalar against array samples, the hold outside its
interval, and the YAML configs that build them."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from puma_env import trajectories as tr

CONFIG_DIR = Path(__file__).resolve().parents[1] / "configs" / "trajectories"
ALL_PRESETS = tr.PRESET_NAMES + tr.JOINT_PRESET_NAMES

# --- all presets --------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ALL_PRESETS)
def test_preset_velocity_is_continuous_and_the_derivative_of_position(name):
    traj = tr.preset(name)
    dt = 1e-3
    t = np.arange(0.0, traj.duration, dt)
    p, dp, ddp = traj.sample(t)
    bound_v = np.abs(dp).max() + 1e-9
    bound_a = np.abs(ddp).max() + 1e-9
    assert np.isfinite(bound_v) and np.isfinite(bound_a)
    assert np.abs(np.diff(p, axis=0)).max() <= bound_v * dt * 1.001  # position moves by at most v dt
    assert np.abs(np.diff(dp, axis=0)).max() <= bound_a * dt * 1.001  # no velocity jump inside [0, T]
    h = 1e-6
    inner = t[(t > h) & (t < traj.duration - h)]
    fd_v = (traj.sample(inner + h)[0] - traj.sample(inner - h)[0]) / (2 * h)
    np.testing.assert_allclose(fd_v, traj.sample(inner)[1], atol=1e-6)
    # acceleration = derivative of velocity wherever the acceleration itself does not jump
    v_plus, a_plus = traj.sample(inner + h)[1:]
    v_minus, a_minus = traj.sample(inner - h)[1:]
    smooth = np.all(np.abs(a_plus - a_minus) < 1e-4, axis=1)
    assert smooth.mean() > 0.99
    # 2.3e-7 at most over the presets (central differences at h = 1e-6)
    np.testing.assert_allclose(((v_plus - v_minus) / (2 * h))[smooth], traj.sample(inner)[2][smooth], atol=5e-6)


@pytest.mark.parametrize("name", ALL_PRESETS)
def test_scalar_and_array_samples_agree(name):
    traj = tr.preset(name)
    T = traj.duration
    times = np.concatenate([[-1.0, 0.0, T, T + 1.0], np.random.default_rng(0).uniform(0.0, T, 50)])
    p, dp, ddp = traj.sample(times)
    assert p.shape == dp.shape == ddp.shape == (times.size, 3)
    for k, t in enumerate(times):
        ps, dps, ddps = traj.sample(float(t))
        assert ps.shape == dps.shape == ddps.shape == (3,)
        np.testing.assert_allclose(ps, p[k], atol=1e-13)
        np.testing.assert_allclose(dps, dp[k], atol=1e-13)
        np.testing.assert_allclose(ddps, ddp[k], atol=1e-13)
    for t in (np.float32(0.5), np.array(0.5), 1):
        assert traj.sample(t)[0].shape == (3,)
    assert traj.sample([0.0, 0.1])[0].shape == (2, 3)


@pytest.mark.parametrize("name", ALL_PRESETS)
def test_preset_holds_outside_its_interval(name):
    traj = tr.preset(name)
    assert isinstance(traj, tr.Trajectory) and traj.space in ("joint", "task")
    for t, ref in ((-0.5, 0.0), (traj.duration + 0.5, traj.duration)):
        p, dp, ddp = traj.sample(t)
        np.testing.assert_allclose(p, traj.sample(ref)[0], atol=1e-15)
        np.testing.assert_array_equal(dp, 0.0)
        np.testing.assert_array_equal(ddp, 0.0)
    with pytest.raises(ValueError, match="finite"):
        traj.sample(float("nan"))
    with pytest.raises(ValueError, match="finite"):
        traj.sample(np.array([0.0, np.inf]))


def test_presets_are_new_objects_and_unknown_names_fail():
    assert tr.preset("circle") is not tr.preset("circle")
    assert tr.preset("circle") == tr.Circle()
    assert tr.PRESET_NAMES == ("circle", "blended_circles", "line", "square", "word")
    with pytest.raises(ValueError, match=r"unknown trajectory preset 'spiral'.*circle, blended_circles, line"):
        tr.preset("spiral")


# --- configs ------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", tr.PRESET_NAMES)
def test_yaml_configs_load_to_the_presets(name):
    assert tr.load_trajectory(CONFIG_DIR / f"{name}.yaml") == tr.preset(name)


def test_config_forms():
    assert tr.trajectory_from_config({"preset": "square"}) == tr.preset("square")
    circle = tr.trajectory_from_config({"type": "circle", "center": [0.6, 0.35], "radius": 0.1})
    assert circle == tr.Circle(radius=0.1)
    spline = tr.trajectory_from_config(
        {"type": "via_points", "points": [list(p) for p in tr.B1_POINTS], "times": list(tr.B1_TIMES)}
    )
    assert spline.space == "joint" and spline.duration == 5.0
    move = tr.trajectory_from_config({"type": "min_duration", "q0": [0, 0, 0], "qf": [0.5, 0.5, 0.5]})
    assert move.duration > 0.0


@pytest.mark.parametrize(
    "config, match",
    [
        ({"type": "circle", "radius": 0.1, "raduis": 0.2}, r"unknown keys \['raduis'\].*valid keys: type, center"),
        ({"type": "spiral"}, "unknown trajectory type 'spiral'; valid types: circle, blended_circle"),
        (
            {"type": "blended_circles"},  # a preset's name, not a type's
            re.escape("unknown trajectory type 'blended_circles' ('blended_circles' is a preset: {preset: "),
        ),
        ({"radius": 0.1}, "needs 'preset' or 'type'"),
        ({"preset": "square", "radius": 0.1}, r"extra keys \['radius'\]"),
        ({"preset": "squares"}, "unknown trajectory preset 'squares'"),
        ({"type": "via_points", "points": [[0, 0, 0], [1, 1, 1]]}, r"needs the keys \['times'\]"),
        ({"type": "circle", "radius": "big"}, "circle.*radius"),
        ({"type": "circle", "radius": 0.5}, "out of reach at t="),
        ([1, 2], "must be a mapping"),
    ],
)
def test_config_errors_name_the_problem(config, match):
    with pytest.raises(ValueError, match=match):
        tr.trajectory_from_config(config)


def test_config_check_can_be_disabled(tmp_path):
    assert tr.trajectory_from_config({"type": "circle", "radius": 0.5}, check=False).radius == 0.5
    bad = tmp_path / "bad.yaml"
    bad.write_text("type: circle\nradius: 0.5\n")
    with pytest.raises(ValueError, match=r"bad\.yaml: infeasible trajectory: out of reach"):
        tr.load_trajectory(bad)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(ValueError, match="YAML mapping"):
        tr.load_trajectory(bad)
