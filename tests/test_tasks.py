"""The task distribution: sampled paths, the random-task env, the reward terms, the path sets."""

from __future__ import annotations

import math
import re

import gymnasium as gym
import numpy as np
import pytest
from messages import GYMNASIUM_CHECKER_WARNINGS, exactly, recorded_warnings

import puma_env
from puma_env import kinematics
from puma_env.env import OBS_SIZE, PREVIOUS_ACTION_OBS_SIZE, PumaTrackEnv
from puma_env.model import load_model
from puma_env.rewards import REWARD_TERMS, RewardWeights, reward_terms
from puma_env.trajectories import check_feasible, trajectory_from_config
from puma_env.trajectories.sampler import PATH_KINDS, PathDistribution, draw_path_config, sample_path
from train.path_sets import TEST_SET, load_path_set


def test_sampled_paths_are_feasible_in_range_and_of_every_kind():
    rng = np.random.default_rng(5)
    model = load_model()
    kinds = set()
    for _ in range(20):  # seed 5 draws every kind within the first 9
        trajectory, config = sample_path(rng, model)
        kinds.add(config["type"])
        assert 5.0 - 1e-9 <= trajectory.duration <= 20.0 + 1e-9
        assert check_feasible(trajectory, model).ok
        assert -0.5 <= trajectory.sample(0.0)[0][2] <= 0.5  # the tool angle alpha_d
        again = trajectory_from_config(config)  # the config rebuilds the same path
        t = np.linspace(0.0, trajectory.duration, 50)
        np.testing.assert_array_equal(again.sample(t)[0], trajectory.sample(t)[0])
    assert kinds == set(PATH_KINDS)


def test_polylines_have_3_to_6_points_and_words_1_to_4_letters():
    rng = np.random.default_rng(11)
    seen = {"polyline": [], "word": []}
    for _ in range(300):
        config = draw_path_config(rng)
        if config is not None and config["type"] in seen:
            seen[config["type"]].append(len(config["points"]) if config["type"] == "polyline" else len(config["text"]))
    assert set(seen["polyline"]) == {3, 4, 5, 6}
    assert set(seen["word"]) == {1, 2, 3, 4}


def test_same_generator_state_same_path():
    a = np.random.default_rng(3)
    b = np.random.default_rng(3)
    for _ in range(5):
        assert sample_path(a)[1] == sample_path(b)[1]
    assert sample_path(np.random.default_rng(4))[1] != sample_path(np.random.default_rng(3))[1]


def test_unreachable_distribution_gives_a_clear_error_after_max_tries():
    far = PathDistribution(weights=(0, 1, 0, 0), center_x=(1.5, 1.6), max_tries=5)
    with pytest.raises(ValueError, match=r"no feasible path in 5 draws .*out of reach"):
        sample_path(np.random.default_rng(0), dist=far)


def test_a_plant_that_cannot_hold_the_arm_at_the_starts_is_named_as_the_cause():
    # Before: "... torque of joint 1 exceeds its limit ... Narrow the ranges (region, centre,
    # radius, speed) or raise max_tries", while no range of speeds helps an arm it cannot hold still.
    heavy = load_model(payload=30.0)
    with pytest.raises(ValueError) as error:
        sample_path(np.random.default_rng(0), heavy, PathDistribution(max_tries=8))
    message = str(error.value)
    assert message.startswith("no feasible path in 8 draws (max_tries) from this distribution; the last: ")
    found = re.search(
        r"\. The plant \(payload 30 kg\) cannot do the sampled paths: holding the arm still at the start already "
        r"needs more than the torque limits in (\d) of the (\d) draws checked \(the last: joint 1, (\d+\.\d) Nm at "
        r"rest, over its limit of 156\.4 Nm\)\. Lighten the plant, or draw the paths where it can hold the arm "
        r"\(region, centre\)$",
        message,
    )
    assert found, message
    held, checked, torque = int(found[1]), int(found[2]), float(found[3])
    assert checked >= held > checked / 2 and torque > 156.4
    with pytest.raises(ValueError, match=r"Narrow the ranges \(region, centre, radius, speed\) or raise max_tries$"):
        sample_path(np.random.default_rng(0), load_model(payload=10.0), PathDistribution(max_tries=1, speed=(2.0, 2.0)))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"duration": (0.0, 5.0)},
            "duration must be a pair of finite numbers with 0 < low <= high <= 3600, got (0.0, 5.0)",
        ),
        (
            {"weights": (0, 0, 0, 0)},
            "weights must be 4 numbers >= 0, not all 0 (for ('circle', 'blended_circle', 'polyline', 'word')), "
            "got (0, 0, 0, 0)",
        ),
        ({"points": (1, 3)}, "points must be a pair of integers 2 <= low <= high, got (1, 3)"),
        ({"max_tries": 0}, "max_tries must be a whole number >= 1, got 0"),
    ],
)
def test_bad_distribution_is_rejected(kwargs, message):
    with pytest.raises(ValueError, match=exactly(message)):
        PathDistribution(**kwargs)


def test_sample_path_rejects_a_non_generator():
    with pytest.raises(ValueError, match=r"numpy\.random\.Generator"):
        sample_path(np.random.RandomState(0))  # type: ignore[arg-type]


def _episode_length(env: PumaTrackEnv, seed: int | None = None) -> tuple[int, float]:
    env.reset(seed=seed)
    steps, done = 0, False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.zeros(3))
        steps += 1
        done = terminated or truncated
    assert truncated and not terminated
    return steps, env.trajectory.duration


def test_random_env_draws_a_new_path_per_reset_from_its_seed_and_truncates_at_its_end():
    env = gym.make(puma_env.ENV_ID, trajectory="random", max_position_error=10.0).unwrapped
    env.reset(seed=1)
    first = env.trajectory
    env.reset()
    assert env.trajectory != first
    env.reset(seed=1)
    assert env.trajectory == first  # the env's seeded RNG decides the paths
    steps, duration = _episode_length(env, seed=2)
    assert steps == round(duration / env.dt)


def test_random_env_passes_both_env_checkers():
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    checked = recorded_warnings(lambda: gym_check(PumaTrackEnv(trajectory="random", observe_previous_action=True)))
    assert checked == GYMNASIUM_CHECKER_WARNINGS
    assert recorded_warnings(lambda: sb3_check(PumaTrackEnv(trajectory="random"), warn=True)) == set()


def test_previous_action_observation_is_opt_in():
    plain = PumaTrackEnv(trajectory="random")
    extended = PumaTrackEnv(trajectory="random", observe_previous_action=True)
    assert plain.observation_space.shape == (OBS_SIZE,) == (31,)
    assert extended.observation_space.shape == (PREVIOUS_ACTION_OBS_SIZE,) == (34,)
    obs, _ = extended.reset(seed=0)
    np.testing.assert_array_equal(obs[31:], 0.0)
    plain_obs, _ = plain.reset(seed=0)
    np.testing.assert_array_equal(obs[:31], plain_obs)
    obs, *_ = extended.step(np.array([0.5, -2.0, 0.25]))
    np.testing.assert_array_equal(obs[31:], [0.5, -1.0, 0.25])  # the clipped action
    with pytest.raises(ValueError, match=exactly("observe_previous_action must be True or False, got 1")):
        PumaTrackEnv(observe_previous_action=1)  # type: ignore[arg-type]


def test_the_observation_flags_take_numpy_bools():
    # Before: "observe_previous_action must be True or False, got np.True_".
    env = PumaTrackEnv(observe_previous_action=np.bool_(True), observe_error_integral=np.bool_(False))
    assert env.observe_previous_action is True and env.observe_error_integral is False
    assert env.observation_space.shape == (PREVIOUS_ACTION_OBS_SIZE,)


def test_error_integral_observation_sums_the_pose_error_and_restarts_at_zero():
    from controllers import OperationalSpaceController
    from puma_env.kinematics import wrap_angle
    from puma_env.observation import ERROR_INTEGRAL_OBS_SCALE

    kwargs = {"trajectory": "random", "action_mode": "residual", "payload": 1.0}
    env = PumaTrackEnv(residual_controller=OperationalSpaceController(), observe_error_integral=True, **kwargs)
    both = PumaTrackEnv(
        residual_controller=OperationalSpaceController(), observe_error_integral=True, observe_previous_action=True,
        **kwargs,
    )  # fmt: skip
    assert env.observation_space.shape == (34,) and both.observation_space.shape == (37,)
    for episode in range(2):  # the second episode starts from zero again
        obs, info = env.reset(seed=episode)
        obs_both, _ = both.reset(seed=episode)
        np.testing.assert_array_equal(obs[31:], 0.0)
        integral = np.zeros(3)
        for _ in range(150):
            obs, _, terminated, truncated, info = env.step(np.zeros(3))
            obs_both, *_ = both.step(np.zeros(3))
            error = info["x"] - info["x_desired"]
            error[2] = wrap_angle(error[2])
            integral += error * env.dt
            assert not (terminated or truncated)
        expected = np.clip(ERROR_INTEGRAL_OBS_SCALE * integral, -5.0, 5.0)
        np.testing.assert_allclose(obs[31:], expected, rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(obs_both[34:], obs[31:])  # after the previous action
        np.testing.assert_array_equal(obs_both[31:34], 0.0)
        assert 0.05 < np.abs(expected[:2]).max() < 5.0  # the +1 kg bias reads of order one, unclipped
    with pytest.raises(ValueError, match=exactly("observe_error_integral must be True or False, got 'yes'")):
        PumaTrackEnv(observe_error_integral="yes")  # type: ignore[arg-type]


@pytest.mark.parametrize("gain", [0.5, 10.0])
def test_error_observation_gain_scales_only_the_error_entries_before_their_clip(gain):
    from controllers import OperationalSpaceController
    from puma_env.kinematics import wrap_angle
    from puma_env.observation import POSITION_ERROR_OBS_SCALE

    kwargs = {"trajectory": "random", "action_mode": "residual"}
    plain = PumaTrackEnv(residual_controller=OperationalSpaceController(), **kwargs)
    scaled = PumaTrackEnv(residual_controller=OperationalSpaceController(), error_observation_gain=gain, **kwargs)
    plain.reset(seed=3)
    scaled.reset(seed=3)
    action = np.array([1.0, -1.0, 1.0])  # the largest residual: pulls the tip off the path by millimetres
    for _ in range(40):
        obs_plain, reward_plain, *_ = plain.step(action)
        obs, reward, _, _, info = scaled.step(action)
    np.testing.assert_array_equal(np.delete(obs, range(24, 30)), np.delete(obs_plain, range(24, 30)))
    assert reward == reward_plain  # the same states: the gain changes what is observed, nothing else
    assert np.abs(obs_plain[24:30]).max() < 5.0  # unclipped at gain 1, so the expected value is exact
    np.testing.assert_allclose(obs[24:30], np.clip(gain * obs_plain[24:30], -5.0, 5.0), rtol=1e-12)
    error = info["x"] - info["x_desired"]
    error[2] = wrap_angle(error[2])
    np.testing.assert_allclose(obs[24:27], np.clip(gain * POSITION_ERROR_OBS_SCALE * error, -5.0, 5.0), rtol=1e-9)
    if gain > 1.0:
        assert np.abs(obs[24:30]).max() == 5.0  # the larger gain saturates within these centimetres
    for bad in (0.0, -1.0, float("nan"), "10"):
        shown = "nan" if bad != bad else repr(bad)
        with pytest.raises(
            ValueError, match=exactly(f"error_observation_gain must be a finite number > 0, got {shown}")
        ):
            PumaTrackEnv(error_observation_gain=bad)  # type: ignore[arg-type]


def test_reward_terms_equal_their_documented_formulas():
    w = RewardWeights(position=0.7, position_scale=0.02, orientation=0.4, orientation_scale=0.1, effort=0.01,
                      smoothness=0.3)  # fmt: skip
    env = PumaTrackEnv(trajectory="random", reward_weights=w)
    env.reset(seed=4)
    previous = np.zeros(3)
    for action in ([0.2, -0.1, 0.05], [0.9, 3.0, -0.4], [0.0, 0.0, 0.0]):
        _, reward, _, _, info = env.step(np.asarray(action))
        a = np.clip(action, -1.0, 1.0)
        expected = {
            "reward_position": 0.7 * (1 - math.tanh(info["position_error"] / 0.02)),
            "reward_orientation": 0.4 * (1 - math.tanh(info["orientation_error"] / 0.1)),
            "reward_effort": -0.01 * float(np.sum(a**2)),
            "reward_smoothness": -0.3 * float(np.sum((a - previous) ** 2)),
        }
        for key, value in expected.items():
            assert info[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key
        assert reward == pytest.approx(sum(expected.values()), rel=1e-12)
        previous = a
    low, high = w.bounds
    assert (low, high) == (-3 * 0.01 - 12 * 0.3, 1.1)


def test_reward_terms_batched_equal_one_env_each():
    w = RewardWeights()
    rng = np.random.default_rng(0)
    e, ea = rng.uniform(0, 0.1, 4), rng.uniform(0, 1, 4)
    a, ap = rng.uniform(-1, 1, (4, 3)), rng.uniform(-1, 1, (4, 3))
    batch = reward_terms(w, e, ea, a, ap)
    assert tuple(batch) == REWARD_TERMS
    for i in range(4):
        one = reward_terms(w, float(e[i]), float(ea[i]), a[i].tolist(), ap[i].tolist())
        for key in REWARD_TERMS:
            assert batch[key][i] == pytest.approx(one[key], rel=1e-12, abs=1e-15)


def test_reward_weights_reject_bad_values():
    with pytest.raises(
        ValueError, match=exactly("reward weight orientation_scale must be a finite number > 0 [rad], got 0.0")
    ):
        RewardWeights(orientation_scale=0.0)
    with pytest.raises(ValueError, match=exactly("reward weight smoothness must be a finite number >= 0, got -1.0")):
        RewardWeights(smoothness=-1.0)


def test_shipped_test_set_has_at_least_20_feasible_paths():
    paths = load_path_set(TEST_SET)
    assert len(paths) >= 20
    assert {p["type"] for p in paths} == set(PATH_KINDS)


def test_the_envs_tool_angle_error_is_wrapped():
    """A tool angle a turn away is the same pose: alpha = -pi + 0.01 against alpha_d = pi - 0.01
    is an error of 0.02 rad, not 2 pi - 0.02."""
    from controller_references import reaching_the_angle_itself

    from puma_env.model import default_link_lengths
    from puma_env.observation import track

    q = reaching_the_angle_itself(np.array([0.6, 0.35, -math.pi + 0.01]))[None]  # the wrap is needed
    desired = np.zeros((1, 9))
    desired[0, :3] = (0.6, 0.35, math.pi - 0.01)
    tracking = track(q, np.zeros((1, 3)), desired, default_link_lengths())
    np.testing.assert_allclose(tracking.pose_error[0], (0.0, 0.0, 0.02), atol=1e-9)
    np.testing.assert_allclose(tracking.orientation_error, [0.02], atol=1e-9)


def test_the_envs_position_error_is_the_tips_distance_from_the_path():
    """info's errors from q and the path, not from the env's own x and x_desired."""
    from puma_env.env import PumaTrackEnv

    env = PumaTrackEnv(trajectory="circle")
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    for _ in range(20):
        _, _, _, _, info = env.step(rng.uniform(-0.3, 0.3, 3))
        tip = kinematics.forward(info["q"])
        desired = env.trajectory.sample(info["time"])[0]
        assert info["position_error"] == pytest.approx(math.hypot(*(tip - desired)[:2]), rel=1e-9, abs=1e-12)
        alpha = (tip[2] - desired[2] + math.pi) % (2 * math.pi) - math.pi
        assert info["orientation_error"] == pytest.approx(abs(alpha), rel=1e-9, abs=1e-12)
    assert info["position_error"] > 1e-3  # the random torques moved the tip off the path
