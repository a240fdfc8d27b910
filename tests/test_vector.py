"""The native vector env and the SB3 adapter: env i equals a single PumaTrack-v0 seeded s + i."""

from __future__ import annotations

import inspect

import gymnasium as gym
import numpy as np
import pytest
from messages import exactly
from twins import assert_same_outputs, assert_untouched

import puma_env
from puma_env.env import PumaTrackEnv
from puma_env.vector import PumaTrackVectorEnv

NOISY = {"torque_noise_scale": 0.01, "observation_noise_scale": 0.01, "payload_range": (0.0, 1.0),
         "friction_scale_range": (0.8, 1.2)}  # fmt: skip


def make_vec(num_envs: int, **kwargs) -> PumaTrackVectorEnv:
    return gym.make_vec(puma_env.ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)


def assert_same_step(single: tuple, batch: tuple, i: int) -> None:
    obs, reward, terminated, truncated, info = single
    b_obs, b_reward, b_terminated, b_truncated, b_info = batch
    np.testing.assert_allclose(b_obs[i], obs, rtol=0, atol=1e-12)
    assert abs(b_reward[i] - reward) <= 1e-12
    assert (b_terminated[i], b_truncated[i]) == (terminated, truncated)
    for key, value in info.items():
        if key == "termination_reason":
            assert b_info[key][i] == value
        else:
            np.testing.assert_allclose(b_info[key][i], value, rtol=0, atol=1e-12, err_msg=key)
        assert b_info[f"_{key}"][i]


def run_against_singles(kwargs: dict, num_envs: int, seed: int, actions: np.ndarray) -> int:
    """Step the vector env and num_envs single envs side by side (the singles reset themselves as
    the vector env's next-step autoreset does); returns how many autoresets happened."""
    vec = make_vec(num_envs, **kwargs)
    singles = [gym.make(puma_env.ENV_ID, **kwargs) for _ in range(num_envs)]
    b_obs, b_info = vec.reset(seed=seed)
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=seed + i)
        assert_same_step((obs, 0.0, False, False, info), (b_obs, np.zeros(num_envs), [False] * num_envs,
                         [False] * num_envs, b_info), i)  # fmt: skip
    ended, resets = np.zeros(num_envs, bool), 0
    for a in actions:
        batch = vec.step(a)
        for i, env in enumerate(singles):
            if ended[i]:
                obs, info = env.reset()
                single = (obs, 0.0, False, False, info)
                resets += 1
            else:
                single = env.step(a[i])
            assert_same_step(single, batch, i)
        ended = batch[2] | batch[3]
    vec.close()
    return resets


def test_make_vec_returns_the_native_vector_env():
    vec = make_vec(3)
    assert isinstance(vec, PumaTrackVectorEnv)
    assert vec.num_envs == 3 and vec.observation_space.shape == (3, 31) and vec.action_space.shape == (3, 3)
    assert vec.metadata["autoreset_mode"] is gym.vector.AutoresetMode.NEXT_STEP
    assert vec.core.plants.nthread >= 1
    vec.close()


@pytest.mark.parametrize(
    "extra", [{}, {"trajectory": "random", "observe_previous_action": True, "observe_error_integral": True}]
)
def test_env_i_equals_single_env_seeded_s_plus_i_across_autoresets(extra):
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, (100, 4, 3)).astype(np.float32)
    resets = run_against_singles({**NOISY, **extra}, num_envs=4, seed=11, actions=actions)
    assert resets >= 8  # random torques leave the path within about 30 steps


def test_whole_episode_truncation_and_autoreset_in_residual_mode():
    from controllers import OperationalSpaceController

    # A fifth of C1 (1 s, 100 steps): truncation and the autoreset after it do not depend on the length.
    kwargs = {"trajectory": {"type": "circle", "turns": 0.2}, "action_mode": "residual", "torque_noise_scale": 0.005}
    vec = make_vec(2, residual_controller=OperationalSpaceController(), **kwargs)
    singles = [gym.make(puma_env.ENV_ID, residual_controller=OperationalSpaceController(), **kwargs) for _ in range(2)]
    b_obs, _ = vec.reset(seed=3)
    for i, env in enumerate(singles):
        np.testing.assert_allclose(env.reset(seed=3 + i)[0], b_obs[i], rtol=0, atol=1e-12)
    steps = singles[0].unwrapped.core.max_steps[0]
    zero = np.zeros((2, 3), np.float32)
    ended = np.zeros(2, bool)
    for k in range(steps + 3):
        batch = vec.step(zero)
        for i, env in enumerate(singles):
            if ended[i]:
                obs, info = env.reset()
                single = (obs, 0.0, False, False, info)
            else:
                single = env.step(zero[i])
            assert_same_step(single, batch, i)
        if k == steps - 1:
            assert batch[3].all() and not batch[2].any()  # both episodes ran to the end
        ended = batch[2] | batch[3]
    vec.close()


def test_each_env_may_track_its_own_trajectory():
    vec = make_vec(2, trajectory=["circle", "blended_circles"])
    _, info = vec.reset(seed=0)
    assert not np.allclose(vec.core.duration[0], vec.core.duration[1])
    for _ in range(3):
        _, _, _, _, info = vec.step(np.zeros((2, 3), np.float32))
    single = gym.make(puma_env.ENV_ID, trajectory="blended_circles")
    single.reset(seed=1)
    for _ in range(3):
        *_, single_info = single.step(np.zeros(3, np.float32))
    np.testing.assert_allclose(info["x_desired"][1], single_info["x_desired"], rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match=exactly("trajectory: got a sequence of 3 for num_envs=2")):
        make_vec(2, trajectory=["circle"] * 3)


@pytest.mark.parametrize(
    ("action", "message"),
    [(np.zeros((2, 3)), "actions must have shape (3, 3), got shape (2, 3)"),
     (np.array([[0, 0, 0], [0, 0, 0], [0, np.nan, 0]]), "action must be finite, got [0.0, nan, 0.0] (env 2)"),
     (np.array([[0, 0, 0], [np.inf, 0, 0], [0, 0, 0]]), "action must be finite, got [inf, 0.0, 0.0] (env 1)")],
)  # fmt: skip
def test_bad_action_batch_raises_naming_the_env_and_changes_nothing(action, message):
    # With every noise on: the refused call steps no env, draws no random number and counts no step.
    vec, twin = make_vec(3, **NOISY), make_vec(3, **NOISY)
    for v in (vec, twin):
        v.reset(seed=0)
        v.step(np.full((3, 3), 0.1, np.float32))
    with pytest.raises(ValueError, match=exactly(message)):
        vec.step(action)
    assert_untouched(vec, twin)
    after = np.full((3, 3), -0.2, np.float32)
    assert_same_outputs(vec.step(after), twin.step(after))


class NonFiniteForEnvOne:
    """A batched base controller whose torque for env 1 is not finite (until ``broken`` is False)."""

    def __init__(self, broken: bool = True) -> None:
        self.broken = broken

    def reset(self, trajectories, env_ids):
        pass

    def __call__(self, t, q, dq):
        tau = np.zeros_like(q)
        tau[1, 2] = np.inf if self.broken else 0.0
        return tau


def test_a_non_finite_base_torque_names_the_env_and_changes_nothing():
    base = NonFiniteForEnvOne()
    vec = make_vec(3, action_mode="residual", residual_controller=base, **NOISY)
    twin = make_vec(3, action_mode="residual", residual_controller=NonFiniteForEnvOne(broken=False), **NOISY)
    vec.reset(seed=0)
    twin.reset(seed=0)
    with pytest.raises(
        ValueError, match=exactly("residual_controller returned non-finite torques [0.0, 0.0, inf] [Nm] (env 1)")
    ):
        vec.step(np.zeros((3, 3), np.float32))
    assert_untouched(vec, twin)
    base.broken = False  # mended: the next step is the twin's
    after = np.full((3, 3), 0.1, np.float32)
    assert_same_outputs(vec.step(after), twin.step(after))


def test_unstable_env_terminates_alone(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    vec = make_vec(3)
    vec.reset(seed=0)
    before, *_ = vec.step(np.zeros((3, 3), np.float32))
    vec.core.plants.qvel[1] = 1e300
    obs, reward, terminated, truncated, info = vec.step(np.zeros((3, 3), np.float32))
    assert terminated.tolist() == [False, True, False] and not truncated.any()
    assert info["termination_reason"].tolist() == [None, "unstable", None]
    assert np.isfinite(obs).all() and np.isfinite(reward).all()
    np.testing.assert_array_equal(obs[1], before[1])
    assert info["time"][0] == info["time"][2] > info["time"][1]
    obs, _, terminated, _, info = vec.step(np.zeros((3, 3), np.float32))  # env 1 autoresets
    assert not terminated.any() and info["time"][1] == 0.0 and np.isfinite(obs).all()


@pytest.mark.parametrize("mode", ["next_step", "disabled"])
def test_the_reward_is_the_sum_of_its_terms_at_reset_unstable_autoreset_and_frozen_steps(tmp_path, monkeypatch, mode):
    """Where no reward is earned (a reset, an unstable step, the autoreset step, an env held frozen)
    the reward is 0 and so is each of its terms in ``info``."""
    from puma_env.rewards import REWARD_TERMS

    def assert_sums(reward, info):
        np.testing.assert_allclose(reward, sum(info[name] for name in REWARD_TERMS), rtol=0, atol=1e-12)

    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
    vec = make_vec(3, autoreset_mode=mode)
    assert_sums(np.zeros(3), vec.reset(seed=0)[1])
    vec.step(np.zeros((3, 3), np.float32))
    vec.core.plants.qvel[1] = 1e300
    for _ in range(2):  # env 1: unstable, then its autoreset (next_step) or frozen (disabled)
        _, reward, _, _, info = vec.step(np.zeros((3, 3), np.float32))
        assert reward[1] == 0.0 and reward[0] != 0.0
        assert_sums(reward, info)


def test_gymnasium_vector_checks():
    from gymnasium.utils.env_checker import data_equivalence
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    a, b = make_vec(2, **NOISY), make_vec(2, **NOISY)
    obs_a, info_a = a.reset(seed=5)
    obs_b, info_b = b.reset(seed=5)
    assert data_equivalence((obs_a, info_a), (obs_b, info_b), exact=True)
    assert a.observation_space.contains(obs_a)
    a.action_space.seed(0)
    actions = [a.action_space.sample() for _ in range(40)]
    for act in actions:  # same seed, same actions: the same results, fresh arrays every step
        step_a, step_b = a.step(act), b.step(act)
        assert data_equivalence(step_a, step_b, exact=True)
        assert not np.shares_memory(step_a[0], obs_a)
        obs_a = step_a[0]
        assert a.observation_space.contains(obs_a)
    c = make_vec(2, **NOISY)
    assert not np.array_equal(c.reset(seed=6)[0], a.reset(seed=5)[0])
    stats = RecordEpisodeStatistics(make_vec(2))
    stats.reset(seed=0)
    for _ in range(80):
        stats.step(np.ones((2, 3), np.float32))
    assert len(stats.return_queue) >= 2  # episodes ended and were counted


def test_reset_mask_resets_only_the_masked_envs():
    vec = make_vec(3)
    vec.reset(seed=0)
    for _ in range(5):
        obs, *_ = vec.step(np.zeros((3, 3), np.float32))
    new_obs, info = vec.reset(seed=[None, 7, None], options={"reset_mask": (mask := np.array([False, True, False]))})
    np.testing.assert_array_equal(new_obs[[0, 2]], obs[[0, 2]])
    assert info["time"][1] == 0.0 and info["_time"].tolist() == [False, True, False]
    assert not any(np.shares_memory(info["_time"], other) for other in (info["_q"], mask))  # own arrays
    np.testing.assert_allclose(new_obs[1], gym.make(puma_env.ENV_ID).reset(seed=7)[0], rtol=0, atol=1e-12)


def test_the_sb3_face_refuses_a_wrapped_vector_env_whose_wrappers_it_would_skip():
    from gymnasium.wrappers.vector import TransformReward

    from puma_env.sb3 import PumaTrackSB3VecEnv

    wrapped = TransformReward(make_vec(2), lambda r: 0 * r)
    with pytest.raises(
        ValueError,
        match=exactly(
            "PumaTrackSB3VecEnv steps the PumaTrackVectorEnv itself, so it would skip the wrappers around it "
            "(TransformReward): pass the bare vector env and wrap the SB3 face (SB3's VecEnvWrapper) instead"
        ),
    ):
        PumaTrackSB3VecEnv(wrapped)


def test_a_reset_option_it_does_not_know_is_refused_not_ignored():
    vec = make_vec(2)
    vec.reset(seed=0, options={})  # no option: every env, as options=None
    with pytest.raises(ValueError, match=exactly("options: unknown key(s) ['env_ids']; valid: ['reset_mask']")):
        vec.reset(seed=0, options={"env_ids": [1]})


def test_make_vec_max_episode_steps_truncates_as_timelimit_does_on_sync_envs():
    # Before: TypeError, an unexpected keyword argument 'max_episode_steps' (make_vec passes it on).
    native = gym.make_vec(puma_env.ENV_ID, num_envs=2, max_episode_steps=7)
    sync = gym.make_vec(puma_env.ENV_ID, num_envs=2, vectorization_mode="sync", max_episode_steps=7)
    native.reset(seed=0), sync.reset(seed=0)
    for step in range(16):
        a, b = native.step(np.zeros((2, 3))), sync.step(np.zeros((2, 3)))
        np.testing.assert_allclose(a[0], b[0], rtol=0, atol=1e-12)
        assert a[3].tolist() == b[3].tolist() == [step in (6, 14)] * 2
    with pytest.raises(ValueError, match=exactly("max_episode_steps must be a whole number >= 1, got 0")):
        make_vec(2, max_episode_steps=0)


def test_vector_env_takes_the_single_env_arguments():
    single = list(inspect.signature(PumaTrackEnv.__init__).parameters.items())[1:]
    vector = list(inspect.signature(PumaTrackVectorEnv.__init__).parameters.items())[2:]
    assert [(k, p.default) for k, p in single] == [(k, p.default) for k, p in vector[:-2]]
    assert [k for k, _ in vector[-2:]] == ["autoreset_mode", "max_episode_steps"]  # the vector env's own
    with pytest.raises(ValueError, match=exactly("num_envs must be a whole number >= 1, got 0")):
        make_vec(0)
    with pytest.raises(
        ValueError, match=exactly("render_mode must be None or 'rgb_array' for the vector env, got 'human'")
    ):
        make_vec(2, render_mode="human")


def test_rgb_render_gives_one_frame_per_env():
    vec = make_vec(2, render_mode="rgb_array", width=160, height=120)
    vec.reset(seed=0)
    for _ in range(30):
        vec.step(np.array([[1.0, 1.0, 1.0], [-1.0, -1.0, -1.0]], np.float32))
    frames = vec.render()
    assert len(frames) == 2 and all(f.shape == (120, 160, 3) and f.dtype == np.uint8 for f in frames)
    assert frames[0].std() > 5.0 and not np.array_equal(frames[0], frames[1])  # two arms, two poses
    vec.close()


@pytest.mark.needs_egl
@pytest.mark.parametrize(
    "plants", [["default", "default"], ["default", "pumasim", "default", "pumasim"]], ids=["one_plant", "mixed_plants"]
)
def test_each_vector_frame_is_its_single_envs_frame(plants):
    # Before: the vector env placed the bodies (mj_kinematics) but never its camera (mj_camlight):
    # every frame looked out of the world's origin, inside the shoulder. And it drew every env with
    # env 0's model: a pumasim arm with the seed chain's links.
    from puma_env.sb3 import PumaTrackSB3VecEnv

    size = {"trajectory": "random", "render_mode": "rgb_array", "width": 96, "height": 72}  # no drawn path
    vec = PumaTrackVectorEnv(num_envs=len(plants), plant=plants, **size)
    singles = [PumaTrackEnv(plant=plant, **size) for plant in plants]
    for model in (*vec.core.models, *(env.model for env in singles)):
        model.vis.quality.offsamples = 0  # no multisampling: cheaper with software OpenGL
    vec.reset(seed=0)
    actions = np.linspace(-0.3, 0.3, 3 * len(plants), dtype=np.float32).reshape(-1, 3)
    for i, env in enumerate(singles):
        env.reset(seed=i)
        for _ in range(5):
            env.step(actions[i])
    for _ in range(5):
        vec.step(actions)
    frames = vec.render()
    for frame, env in zip(frames, singles, strict=True):
        np.testing.assert_array_equal(frame, env.render())
    # SB3's render() and VecVideoRecorder tile get_images(): the same frames, and again after the
    # single envs drew theirs (each renderer draws in its own OpenGL context).
    for frame, expected in zip(PumaTrackSB3VecEnv(vec).get_images(), frames, strict=True):
        np.testing.assert_array_equal(frame, expected)
    vec.close()
    for env in singles:
        env.close()


def assert_same_info(info: dict, expected: dict) -> None:
    """The same keys, each value of the same type and equal (arrays to 1e-12)."""
    assert info.keys() == expected.keys()
    for key, value in expected.items():
        assert type(info[key]) is type(value), key
        if isinstance(value, np.ndarray):
            assert info[key].dtype == value.dtype and info[key].shape == value.shape, key
            np.testing.assert_allclose(info[key], value, rtol=0, atol=1e-12, err_msg=key)
        elif isinstance(value, float):
            assert info[key] == pytest.approx(value, rel=0, abs=1e-12), key
        else:  # int, bool, None, str
            assert info[key] == value, key


def test_sb3_adapter_equals_dummy_vec_env_and_trains():
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    from puma_env.sb3 import PumaTrackSB3VecEnv

    native = PumaTrackSB3VecEnv(PumaTrackVectorEnv(num_envs=3, **NOISY))
    dummy = DummyVecEnv([lambda: gym.make(puma_env.ENV_ID, **NOISY)] * 3)
    native.seed(4)
    dummy.seed(4)
    np.testing.assert_allclose(native.reset(), dummy.reset(), rtol=0, atol=1e-12)
    actions = np.random.default_rng(1).uniform(-1, 1, (80, 3, 3)).astype(np.float32)
    done_seen = 0
    for a in actions:
        n_obs, n_rew, n_done, n_infos = native.step(a)
        d_obs, d_rew, d_done, d_infos = dummy.step(a)
        np.testing.assert_allclose(n_obs, d_obs, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(n_rew, d_rew)
        np.testing.assert_array_equal(n_done, d_done)
        for n_info, d_info in zip(n_infos + native.reset_infos, d_infos + dummy.reset_infos, strict=True):
            assert_same_info(n_info, d_info)
        done_seen += int(n_done.sum())
    assert done_seen >= 3
    model = SAC("MlpPolicy", VecMonitor(native), learning_starts=50, batch_size=32, seed=0, device="cpu",
                policy_kwargs={"net_arch": [16, 16]})  # fmt: skip
    model.learn(total_timesteps=120)
    assert model.num_timesteps >= 120


def test_the_sb3_face_renders_the_envs_frames_tiled_as_sb3_does():
    from puma_env.sb3 import PumaTrackSB3VecEnv

    vec = make_vec(2, render_mode="rgb_array", width=80, height=60)
    sb3 = PumaTrackSB3VecEnv(vec)
    sb3.reset()
    frames = vec.render()
    assert sb3.render_mode == "rgb_array"
    np.testing.assert_array_equal(sb3.render(), np.vstack(frames))  # SB3's tile_images: 2 frames, one column
    sb3.close()
    plain = PumaTrackSB3VecEnv(make_vec(2))
    assert plain.render_mode is None and plain.get_images() == [None, None]
    plain.close()
