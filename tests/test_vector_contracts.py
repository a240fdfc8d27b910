"""The native vector env and its SB3 face keep the contracts of Gymnasium's ``SyncVectorEnv`` and
SB3's ``DummyVecEnv`` of ``gym.make``'d envs: no step or frame before a reset, a time limit that
cuts the K-th step even when it terminates, each env's own attributes, and every random number
drawn from the env's own generator; and, beyond them, a ``num_envs`` whose envs would not fit in the
memory available is refused before any env is built."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from messages import exactly
from stable_baselines3.common.vec_env import DummyVecEnv

import puma_env
from puma_env import memory, vector
from puma_env.memory import size_text
from puma_env.sb3 import PumaTrackSB3VecEnv
from puma_env.vector import ENV_BYTES, PumaTrackVectorEnv

# 0.1 s steps: with zero torques the arm falls off the path (0.3 m) on the 4th step of each episode.
FALLING = {"frame_skip": 100}
NO_RESET = "Cannot call env.step() before calling env.reset()"


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_no_step_or_frame_before_a_reset(render_mode):
    # Before: both stepped an arm never reset (reward about 1, terminated) and drew it.
    size = {"width": 64, "height": 48} if render_mode else {}
    vec = gym.make_vec(puma_env.ENV_ID, num_envs=2, render_mode=render_mode, **size)
    sync = gym.make_vec(puma_env.ENV_ID, num_envs=2, vectorization_mode="sync", render_mode=render_mode, **size)
    zeros = np.zeros((2, 3), np.float32)
    for env in (vec, sync):
        with pytest.raises(ResetNeeded):
            env.step(zeros)
        with pytest.raises(ResetNeeded):
            env.render()
    with pytest.raises(ResetNeeded, match=exactly(f"{NO_RESET} (never reset: env 1)")):
        vec.reset(seed=0, options={"reset_mask": np.array([True, False])})
        vec.step(zeros)
    vec.reset(seed=0)
    assert not vec.step(zeros)[2].any()
    sb3 = PumaTrackSB3VecEnv(PumaTrackVectorEnv(num_envs=2, render_mode=render_mode, **size))
    with pytest.raises(ResetNeeded, match=exactly(NO_RESET)):
        sb3.step(zeros)
    sb3.step_async(zeros)
    with pytest.raises(ResetNeeded, match=exactly(NO_RESET)):
        sb3.step_wait()
    if render_mode:
        with pytest.raises(ResetNeeded):
            sb3.render()
    sb3.reset()
    assert not sb3.step(zeros)[2].any()
    for env in (vec, sync, sb3):
        env.close()


def test_the_sb3_face_has_the_vector_envs_metadata_so_videos_play_at_its_rate():
    from stable_baselines3.common.vec_env import VecVideoRecorder

    # Before: {"render_modes": [...]} alone, and VecVideoRecorder filmed at its default 30 fps.
    for frame_skip, fps in ((10, 100), (20, 50)):
        vec = PumaTrackVectorEnv(num_envs=2, frame_skip=frame_skip, render_mode="rgb_array", width=64, height=48)
        sb3 = PumaTrackSB3VecEnv(vec)
        assert sb3.metadata == {"render_modes": ["rgb_array"], "render_fps": fps}
        assert sb3.get_attr("metadata") == [sb3.metadata] * 2
        recorder = VecVideoRecorder(sb3, "videos", record_video_trigger=lambda step: False)
        assert recorder.frames_per_sec == fps
        sb3.close()


def test_a_k_th_step_that_terminates_is_truncated_too_as_timelimit_makes_it():
    # Before: the native env's K-th step terminated but was not truncated; Gymnasium's TimeLimit
    # truncates every K-th step (gymnasium/wrappers/common.py). The sync envs give the episodes; the
    # K-th steps are counted here, not read from their TimeLimit: importing rl_zoo3 replaces
    # Gymnasium's TimeLimit in the whole process with one that leaves a terminated K-th step untruncated.
    native = gym.make_vec(puma_env.ENV_ID, num_envs=2, max_episode_steps=4, **FALLING)
    sync = gym.make_vec(puma_env.ENV_ID, num_envs=2, vectorization_mode="sync", max_episode_steps=4, **FALLING)
    np.testing.assert_allclose(native.reset(seed=0)[0], sync.reset(seed=0)[0], rtol=0, atol=1e-12)
    both, steps = 0, np.zeros(2, dtype=int)  # each env's steps in its episode (the autoreset step: 0)
    for _ in range(10):
        a, b = native.step(np.zeros((2, 3))), sync.step(np.zeros((2, 3)))
        np.testing.assert_allclose(a[0], b[0], rtol=0, atol=1e-12)
        steps += 1
        assert a[2].tolist() == b[2].tolist() and a[3].tolist() == (steps == 4).tolist()
        both += int((a[2] & a[3]).sum())
        steps[a[2] | a[3]] = -1  # the next step is the autoreset's
    assert both == 4  # steps 4 and 9 of each env
    native.close()
    sync.close()


def dummy(num_envs: int, **kwargs) -> DummyVecEnv:
    return DummyVecEnv([lambda: gym.make(puma_env.ENV_ID, **kwargs) for _ in range(num_envs)])


def test_get_attr_gives_each_envs_own_value_as_a_dummy_vec_env_does():
    # Before: the vector env's attribute, repeated (one seed twice, spec None, no trajectory).
    kwargs = {"frame_skip": 20, "payload": 0.5}
    sb3 = PumaTrackSB3VecEnv(gym.make_vec(puma_env.ENV_ID, num_envs=2, max_episode_steps=9, **kwargs))
    singles = dummy(2, max_episode_steps=9, **kwargs)
    for venv in (sb3, singles):
        venv.seed(0)
        venv.reset()
    for name in ("np_random_seed", "spec", "render_mode", "observation_space", "action_space", "payload", "dt",
                 "torque_limits", "reset_noise_scale", "options"):  # fmt: skip
        got, expected = sb3.get_attr(name), singles.get_attr(name)
        assert len(got) == 2 and all(np.array_equal(g, e) for g, e in zip(got, expected, strict=True)), name
    assert sb3.get_attr("np_random_seed") == [0, 1]
    assert sb3.get_attr("spec", indices=[1]) == singles.get_attr("spec", indices=[1])
    states = [rng.bit_generator.state for rng in sb3.get_attr("np_random")]
    assert states == [rng.bit_generator.state for rng in singles.get_attr("np_random")]
    listed = {"trajectory": ["circle", "line"], "payload": [0.0, 1.0]}  # one value per env
    each = PumaTrackSB3VecEnv(gym.make_vec(puma_env.ENV_ID, num_envs=2, **listed))
    assert [type(t).__name__ for t in each.get_attr("trajectory")] == ["Circle", "PolylinePath"]
    assert each.get_attr("payload") == [0.0, 1.0]
    assert each.get_attr("spec", indices=1) == [gym.make(puma_env.ENV_ID, trajectory="line", payload=1.0).spec]
    assert PumaTrackSB3VecEnv(PumaTrackVectorEnv(num_envs=2)).get_attr("spec") == [None, None]  # not gym.make'd
    with pytest.raises(AttributeError) as refused:
        each.get_attr("core")
    refusal, names = str(refused.value).split("; per env: ")
    assert refusal == "the envs of a PumaTrackSB3VecEnv have no attribute 'core'"
    assert {"np_random_seed", "spec", "trajectory", "payload", "reset_noise_scale"} <= set(names.split(", "))
    assert not each.has_attr("core") and each.has_attr("trajectory")


def test_a_reset_without_a_seed_draws_every_envs_generator_from_the_envs_np_random():
    # Before: two envs with the same np_random started in different states (unseeded generators).
    starts = []
    for _ in range(2):
        vec = PumaTrackVectorEnv(num_envs=2, trajectory="circle")
        vec.np_random = np.random.default_rng(5)
        starts.append(vec.reset()[0])
    np.testing.assert_array_equal(starts[0], starts[1])
    assert not np.array_equal(starts[0][0], starts[0][1])  # each env its own draw
    faces = [PumaTrackSB3VecEnv(PumaTrackVectorEnv(num_envs=2, trajectory="random")) for _ in range(2)]
    for face in faces:
        face.venv.np_random = np.random.default_rng(6)
    np.testing.assert_array_equal(faces[0].reset(), faces[1].reset())
    # An assignment in mid-episode: the noise comes from the new generator from then on.
    noisy = [PumaTrackVectorEnv(num_envs=2, observation_noise_scale=0.01) for _ in range(3)]
    for vec, seed in zip(noisy, (7, 7, 8), strict=True):
        vec.reset(seed=0)
        vec.np_random = np.random.default_rng(seed)
    a, b, c = (vec.step(np.zeros((2, 3)))[0] for vec in noisy)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_an_assigned_np_random_is_the_single_envs_source_from_the_next_step_on():
    # Before: the core kept drawing from the generator of the last reset until the next reset.
    envs = [gym.make(puma_env.ENV_ID, torque_noise_scale=0.01, observation_noise_scale=0.01) for _ in range(3)]
    old = []
    for env, seed in zip(envs, (7, 7, 8), strict=True):
        env.reset(seed=0)
        env.step(np.zeros(3))
        old.append((env.unwrapped.np_random, env.unwrapped.np_random.bit_generator.state))
        env.unwrapped.np_random = np.random.default_rng(seed)
    a, b, c = (env.step(np.zeros(3))[0] for env in envs)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert all(rng.bit_generator.state == state for rng, state in old)  # the old generators draw no more


@pytest.mark.skipif(memory.available_memory() is None, reason="the memory available is known on Linux")
def test_a_batch_far_past_the_memory_available_is_refused_at_once_by_every_way_of_building_it(monkeypatch):
    # Before: each env was built, about 6 KB of RSS apiece, until the kernel killed the process. The
    # first thing built per env raises here, so that a missing check fails the test, not the machine.
    def built(*args):
        raise AssertionError("the envs were being built")

    monkeypatch.setattr(vector, "env_plants", built)
    for build in (
        lambda: PumaTrackVectorEnv(num_envs=10**9),
        lambda: gym.make_vec(puma_env.ENV_ID, num_envs=10**9, vectorization_mode="vector_entry_point"),
        lambda: gym.make_vec(puma_env.ENV_ID, num_envs=10**9),  # the registered default: the same
        lambda: PumaTrackSB3VecEnv(PumaTrackVectorEnv(np.int64(10**9))),
    ):
        with pytest.raises(ValueError, match=r"^num_envs must be at most \d+ with .* got 1000000000: .* TiB$"):
            build()


def test_a_batch_just_past_the_memory_available_is_refused_before_any_env_is_built(monkeypatch):
    available = 3 * ENV_BYTES + 100  # three envs fit, not four
    monkeypatch.setattr(memory, "available_memory", lambda: available)
    message = (
        f"num_envs must be at most 3 with {size_text(available)} of memory available ({size_text(ENV_BYTES)} an env), "
        f"got 4: its envs alone would take {size_text(4 * ENV_BYTES)}"
    )
    built = []
    with monkeypatch.context() as patch:
        patch.setattr(vector, "env_plants", lambda *args: built.append(args))  # the first thing built per env
        for build in (
            lambda: PumaTrackVectorEnv(num_envs=4),
            lambda: gym.make_vec(puma_env.ENV_ID, num_envs=4, vectorization_mode="vector_entry_point"),
        ):
            with pytest.raises(ValueError, match=exactly(message)):
                build()
    assert not built
    # Three envs fit, and build; where the memory available is not known (not Linux), nothing is refused.
    for available_now in (available, None):
        monkeypatch.setattr(memory, "available_memory", lambda value=available_now: value)
        envs = gym.make_vec(puma_env.ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
        assert envs.num_envs == 3 and envs.reset(seed=0)[0].shape == (3, 31)
        envs.close()


def test_a_numpy_count_too_large_is_refused_not_wrapped_round(monkeypatch):
    # Before: np.int64(2 * 10**15) * ENV_BYTES overflowed to a negative number and passed the check.
    monkeypatch.setattr(memory, "available_memory", lambda: 2**30)
    for count in (np.int64(2 * 10**15), np.uint64(2**62)):
        with pytest.raises(ValueError, match=rf"^num_envs must be at most 174762 with 1 GiB .* got {count}: "):
            vector.check_fits(count)
