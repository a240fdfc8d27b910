"""PumaTrack-v0: API conformance, determinism, bad input, episode end, docs vs code."""

from __future__ import annotations

import inspect
import re
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from messages import GYMNASIUM_CHECKER_WARNINGS, exactly, recorded_warnings
from twins import NOISY, assert_same_outputs, assert_untouched

import puma_env
from puma_env.env import OBS_SIZE, PumaTrackEnv, RewardWeights
from puma_env.trajectories import check_feasible


def make(**kwargs) -> PumaTrackEnv:
    return gym.make(puma_env.ENV_ID, **kwargs).unwrapped


@pytest.mark.needs_egl
def test_gymnasium_check_env_with_rendering():
    from gymnasium.utils.env_checker import check_env

    # Built directly (no spec), so the checker renders rgb_array only: "human" needs a display.
    env = PumaTrackEnv(render_mode="rgb_array", width=160, height=120)
    assert recorded_warnings(lambda: check_env(env, skip_render_check=False)) == GYMNASIUM_CHECKER_WARNINGS
    env.close()


def test_sb3_check_env_warns_of_nothing():
    from stable_baselines3.common.env_checker import check_env

    assert recorded_warnings(lambda: check_env(PumaTrackEnv(), warn=True)) == set()


def test_make_without_import_registers():
    code = "import gymnasium as gym; e = gym.make('puma_env:PumaTrack-v0'); print(e.reset(seed=0)[0].shape)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"({OBS_SIZE},)"


def rollout(env: PumaTrackEnv, seed: int, steps: int) -> list[np.ndarray]:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rng = np.random.default_rng(123)
    for _ in range(steps):
        obs, *_ = env.step(rng.uniform(-0.2, 0.2, 3))
        out.append(obs)
    return out


def test_same_seed_same_rollout_bit_for_bit():
    kwargs = dict(torque_noise_scale=0.01, observation_noise_scale=0.01, payload_range=(0.0, 2.0))
    a = rollout(make(**kwargs), seed=7, steps=50)
    b = rollout(make(**kwargs), seed=7, steps=50)
    c = rollout(make(**kwargs), seed=8, steps=50)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[-1], c[-1])


def test_observations_finite_and_not_shared():
    env = make()
    obs0, info0 = env.reset(seed=0)
    obs1, _, _, _, info1 = env.step(np.zeros(3, np.float32))
    assert obs0.shape == (OBS_SIZE,) and np.isfinite(obs0).all() and np.isfinite(obs1).all()
    assert not np.shares_memory(obs0, obs1)
    assert not np.shares_memory(info0["q"], info1["q"])
    assert not np.shares_memory(info1["q"], env.data.qpos)
    kept = obs1.copy()
    obs1[:] = 1e9  # mutating what the env returned must not change the env
    obs2, *_ = env.step(np.zeros(3, np.float32))
    assert np.isfinite(obs2).all() and np.abs(obs2 - kept).max() < 1.0


@pytest.mark.parametrize("after", ["reset", "step"])
def test_editing_what_the_env_returned_in_place_changes_nothing_it_returns_next(tmp_path, monkeypatch, after):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    env = make()
    obs, info = env.reset(seed=0)
    if after == "step":
        obs, *_, info = env.step(np.zeros(3))
    repeated = ("q", "dq", "x", "x_desired", "x_measured", "dx_measured")  # per joint, held on an unstable step
    kept_obs, kept = obs.copy(), {key: info[key].copy() for key in repeated}
    obs[:] = 1e9
    for value in info.values():
        if isinstance(value, np.ndarray):
            value[:] = 7
    env.core.plants.qvel[0] = 1e300  # the next step is unstable: it returns the last finite obs and info
    obs, _, terminated, _, info = env.step(np.zeros(3))
    assert terminated and info["termination_reason"] == "unstable"
    np.testing.assert_array_equal(obs, kept_obs)
    for key in repeated:
        np.testing.assert_array_equal(info[key], kept[key], err_msg=key)


def test_reward_is_sum_of_terms_and_info_keys():
    env = make()
    env.reset(seed=1)
    for a in ([0.1, -0.2, 0.3], [2.0, -3.0, 0.0]):
        _, reward, _, _, info = env.step(np.asarray(a, np.float32))
        terms = ("reward_position", "reward_orientation", "reward_effort", "reward_smoothness")
        assert reward == pytest.approx(sum(info[k] for k in terms))
        assert info["reward_effort"] == pytest.approx(-0.001 * float(np.sum(np.clip(a, -1, 1) ** 2)), rel=1e-6)
    for key in ("time", "q", "dq", "x", "x_desired", "position_error", "orientation_error", "torque",
                "saturated", "clipped_actions", "termination_reason"):  # fmt: skip
        assert key in info
    assert info["clipped_actions"] == 2
    np.testing.assert_allclose(info["torque"], [156.4, -89.4, 0.0])
    np.testing.assert_array_equal(info["saturated"], [True, True, False])


@pytest.mark.parametrize(
    ("action", "message"),
    [([np.nan, 0, 0], r"^action must be finite, got \[nan, 0.0, 0.0\]$"),
     ([0, np.inf, 0], r"^action must be finite, got \[0.0, inf, 0.0\]$"),
     ([0, 0], r"^action must have shape \(3,\), got shape \(2,\)$"),
     (np.zeros((1, 3)), r"^action must have shape \(3,\), got shape \(1, 3\)$")],
)  # fmt: skip
def test_bad_action_raises_and_changes_nothing(action, message):
    # With every noise on: the refused call draws no random number and counts no step.
    env, twin = make(**NOISY), make(**NOISY)
    for e in (env, twin):
        e.reset(seed=0)
        e.step(np.full(3, 0.1))
    qpos, qvel, time = env.data.qpos.copy(), env.data.qvel.copy(), env.data.time
    with pytest.raises(ValueError, match=message):
        env.step(np.asarray(action, dtype=float))
    assert np.array_equal(env.data.qpos, qpos) and np.array_equal(env.data.qvel, qvel)
    assert env.data.time == time
    assert_untouched(env, twin)
    assert_same_outputs(env.step(np.full(3, -0.2)), twin.step(np.full(3, -0.2)))


def test_a_step_checks_its_action_once(monkeypatch):
    # Before: the single env checked the action's type and shape, and the core checked them again.
    import puma_env.env
    import puma_env.validation
    from puma_env.validation import check_real_array

    checked = []

    def counted(name, value):
        checked.append(name)
        return check_real_array(name, value)

    monkeypatch.setattr(puma_env.validation, "check_real_array", counted)
    monkeypatch.setattr(puma_env.env, "check_real_array", counted, raising=False)  # wherever it is called
    env = make()
    env.reset(seed=0)
    env.step(np.zeros(3))
    assert checked == ["action"]


def test_truncates_at_trajectory_end():
    env = make(max_position_error=100.0, reset_noise_scale=0.0)
    env.reset(seed=0)
    steps, truncated, terminated = 0, False, False
    while not (truncated or terminated):
        _, _, terminated, truncated, info = env.step(np.zeros(3))
        steps += 1
    assert truncated and not terminated and steps == 2000
    assert info["time"] == pytest.approx(20.0)


def test_terminates_on_position_error_with_reason():
    env = make(max_position_error=0.05)
    env.reset(seed=0)
    for _ in range(2000):
        _, _, terminated, truncated, info = env.step(np.zeros(3))  # no torque: the arm falls
        if terminated or truncated:
            break
    assert terminated and info["termination_reason"] == "position_error"
    assert info["position_error"] > 0.05


def test_unstable_simulation_terminates_with_finite_observation(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    env = make()
    env.reset(seed=0)
    obs_before, *_ = env.step(np.zeros(3))
    env.core.plants.qvel[0] = 1e300  # blow the state up behind the env's back
    obs, reward, terminated, _, info = env.step(np.zeros(3))
    assert terminated and info["termination_reason"] == "unstable"
    assert np.isfinite(obs).all() and np.isfinite(reward)
    np.testing.assert_array_equal(obs, obs_before)


def test_control_rate_arguments():
    assert make(frame_skip=1).dt == pytest.approx(0.001)
    env = make(control_dt=0.02)
    assert env.frame_skip == 20 and env.metadata["render_fps"] == 50
    with pytest.raises(
        ValueError, match=exactly("control_dt must be a whole multiple of the physics step 0.001 s, got 0.0105")
    ):
        make(control_dt=0.0105)
    # NumPy scalars: float32's 0.01 is 0.009999999776 (before: refused as no whole multiple of 1 ms).
    assert make(control_dt=np.float32(0.01)).frame_skip == 10 and make(control_dt=np.float64(0.02)).frame_skip == 20
    near = float(np.float32(0.0105))
    with pytest.raises(
        ValueError, match=exactly(f"control_dt must be a whole multiple of the physics step 0.001 s, got {near!r}")
    ):
        make(control_dt=np.float32(0.0105))
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match=exactly(f"frame_skip must be a whole number >= 1, got {bad!r}")):
            make(frame_skip=bad)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"payload": -1.0}, "payload must be a finite number >= 0, got -1.0"),
     ({"friction_scale": float("nan")}, "friction_scale must be a finite number >= 0, got nan"),
     ({"max_position_error": 0.0}, "max_position_error must be a finite number > 0, got 0.0"),
     ({"action_mode": "torques"}, "action_mode must be one of ['torque', 'residual'], got 'torques'"),
     ({"action_mode": "residual"},
      "action_mode='residual' needs residual_controller, e.g. controllers.OperationalSpaceController()"),
     ({"reward_weights": {"positon": 1.0}},
      "unknown reward weight(s) ['positon']; valid: ['position', 'position_scale', 'orientation', "
      "'orientation_scale', 'effort', 'smoothness']"),
     ({"payload_range": (2.0, 1.0)}, "payload_range must be a pair 0 <= low <= high of finite numbers, got (2.0, 1.0)"),
     ({"inertia_scale_range": (0.0, 1.2)},
      "inertia_scale_range must be a pair 0.1 <= low <= high <= 10 of finite numbers, got (0.0, 1.2)"),
     ({"trajectory": "circel"},
      "trajectory must be a task-space preset (circle, blended_circles, line, square, word), 'random', a "
      "PathDistribution, a config mapping or a trajectory object, got 'circel'"),
     ({"trajectory": 3.0},
      "trajectory must be a task-space preset (circle, blended_circles, line, square, word), 'random', a "
      "PathDistribution, a config mapping or a trajectory object, got 3.0"),
     ({"render_mode": "video"}, "render_mode must be None or one of ['human', 'rgb_array'], got 'video'")],
)  # fmt: skip
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=exactly(message)):
        PumaTrackEnv(**kwargs)


@pytest.mark.parametrize(("name", "drawn"), [("payload_range", "payload"), ("friction_scale_range", "friction_scale"),
                                             ("inertia_scale_range", "inertia_scale")])  # fmt: skip
def test_a_range_with_equal_ends_is_taken_and_draws_that_value(name, drawn):
    env = PumaTrackEnv(**{name: (1.5, 1.5)})
    assert getattr(env, name) == (1.5, 1.5)
    assert env.reset(seed=0)[1][drawn] == 1.5


class ConstantController:
    def __init__(self, tau):
        self.tau = np.asarray(tau, float)
        self.trajectory = None

    def reset(self, trajectory):
        self.trajectory = trajectory

    def __call__(self, t, q, dq):
        return self.tau.copy()


def test_residual_mode_zero_action_applies_base_torque():
    base = ConstantController([10.0, -5.0, 1.0])
    env = make(action_mode="residual", residual_controller=base, residual_scale=0.1)
    env.reset(seed=0)
    # The episode's path, with its samples at the control instants tabulated (TabulatedTrajectory).
    assert base.trajectory.trajectory is env.trajectory and base.trajectory == env.trajectory
    _, _, _, _, info = env.step(np.zeros(3))
    np.testing.assert_array_equal(info["torque"], [10.0, -5.0, 1.0])
    _, _, _, _, info = env.step(np.ones(3))
    np.testing.assert_allclose(info["torque"], base.tau + 0.1 * env.torque_limits)


def test_a_non_finite_base_torque_raises_and_changes_nothing():
    base = ConstantController([np.nan, 0.0, 0.0])
    env = make(action_mode="residual", residual_controller=base, **NOISY)
    twin = make(action_mode="residual", residual_controller=ConstantController([1.0, 0.0, 0.0]), **NOISY)
    env.reset(seed=0)
    twin.reset(seed=0)
    with pytest.raises(ValueError, match=r"^residual_controller returned non-finite torques \[nan, 0.0, 0.0\] \[Nm\]$"):
        env.step(np.zeros(3))
    assert_untouched(env, twin)
    base.tau[:] = (1.0, 0.0, 0.0)  # the base controller mended: the next step is the twin's
    assert_same_outputs(env.step(np.full(3, 0.1)), twin.step(np.full(3, 0.1)))


def test_domain_randomization_draws_per_episode():
    env = make(payload_range=(0.5, 2.0), friction_scale_range=(1.0, 1.5))
    seen = set()
    for seed in range(4):
        _, info = env.reset(seed=seed)
        assert 0.5 <= info["payload"] <= 2.0 and 1.0 <= info["friction_scale"] <= 1.5
        assert env.model.body("payload").mass[0] == pytest.approx(info["payload"])
        seen.add(round(info["payload"], 6))
    assert len(seen) == 4


def test_inertia_randomization_scales_every_link_and_motor_and_keeps_the_payload():
    nominal = make().model
    links = [b for b in range(nominal.nbody) if b != nominal.body("payload").id]
    env = make(payload_range=(0.5, 2.0), friction_scale_range=(1.0, 1.5), inertia_scale_range=(0.8, 1.3))
    scales = set()
    for seed in range(3):
        _, info = env.reset(seed=seed)
        scale = info["inertia_scale"]
        assert 0.8 <= scale <= 1.3
        np.testing.assert_allclose(env.model.body_mass[links], scale * nominal.body_mass[links], rtol=1e-15)
        np.testing.assert_allclose(env.model.body_inertia[links], scale * nominal.body_inertia[links], rtol=1e-15)
        np.testing.assert_allclose(env.model.dof_armature, scale * nominal.dof_armature, rtol=1e-15)
        assert env.model.body("payload").mass[0] == info["payload"]
        scales.add(scale)
    assert len(scales) == 3


def test_an_inertia_range_leaves_the_payload_and_friction_draws_unchanged():
    ranges = {"payload_range": (0.5, 2.0), "friction_scale_range": (1.0, 1.5)}
    with_inertia = make(**ranges, inertia_scale_range=(0.8, 1.3))
    without = make(**ranges)
    for seed in range(3):
        _, a = with_inertia.reset(seed=seed)
        _, b = without.reset(seed=seed)
        assert (a["payload"], a["friction_scale"]) == (b["payload"], b["friction_scale"])
        assert b["inertia_scale"] == 1.0


def test_every_sampled_path_is_feasible_on_the_envs_own_heavy_plant():
    # 15 kg at the tip: about half the paths feasible on the bare arm need more than its torque limits.
    env = make(trajectory="random", payload=15.0)
    env.reset(seed=0)
    for _ in range(6):
        check_feasible(env.trajectory, env.model).raise_if_infeasible()
        env.reset()


@pytest.mark.needs_egl
def test_rgb_render_shows_the_arm():
    env = make(render_mode="rgb_array", width=200, height=150)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (150, 200, 3) and frame.dtype == np.uint8
    assert frame.std() > 5.0
    env.close()


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec(mode):
    envs = gym.make_vec(puma_env.ENV_ID, num_envs=2, vectorization_mode=mode)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, OBS_SIZE)
    obs, reward, *_ = envs.step(np.zeros((2, 3), np.float32))
    assert np.isfinite(obs).all() and reward.shape == (2,)
    envs.close()


def test_sb3_dummy_vec_env():
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: gym.make(puma_env.ENV_ID)] * 2)
    obs = venv.reset()
    obs, _reward, _done, infos = venv.step(np.zeros((2, 3), np.float32))
    assert obs.shape == (2, OBS_SIZE) and len(infos) == 2


def _doc_table(doc: str, heading: str) -> dict[str, str]:
    section = re.split(r"^\s*# ", doc.split(f"# {heading}\n")[1], flags=re.M)[0]
    rows = re.findall(r"^\s*\| (\w+) \| ([^|]+) \|", section, flags=re.M)
    return {name: default.strip() for name, default in rows if name != "argument"}


def test_docstring_arguments_match_signature():
    table = _doc_table(PumaTrackEnv.__doc__, "Arguments")
    params = {k: v for k, v in inspect.signature(PumaTrackEnv.__init__).parameters.items() if k != "self"}
    assert list(table) == list(params)
    for name, p in params.items():
        assert table[name] == repr(p.default), name


def test_docstring_reward_table_matches_code():
    from puma_env.rewards import REWARD_TERMS

    w = RewardWeights()
    section = re.split(r"^\s*# ", PumaTrackEnv.__doc__.split("# Rewards\n")[1], flags=re.M)[0]
    rows = dict(re.findall(r"^\s*\| (reward_\w+) \| [^|]+ \| ([^|]+) \|", section, flags=re.M))
    assert tuple(rows) == REWARD_TERMS
    assert rows["reward_position"].strip() == f"{w.position}, {w.position_scale} m"
    assert rows["reward_orientation"].strip() == f"{w.orientation}, {w.orientation_scale} rad"
    assert rows["reward_effort"].strip() == f"{w.effort}"
    assert rows["reward_smoothness"].strip() == f"{w.smoothness}"
    low, high = w.bounds
    assert f"``RewardWeights().bounds`` ([{low}, {high:g}])" in section
