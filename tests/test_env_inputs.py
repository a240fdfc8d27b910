"""The env faces' refusals of bad ``reset`` and constructor arguments: a ValueError naming the bad
value and what was expected, raised before any state changes (a refused call leaves the env as it
was), never an allocation of gigabytes or an error at a later call."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
from messages import exactly

import puma_env  # noqa: F401  (registers PumaTrack-v0)
from puma_env.env import PumaTrackEnv
from puma_env.trajectories import preset
from puma_env.vector import PumaTrackVectorEnv


def vector_env() -> PumaTrackVectorEnv:
    return PumaTrackVectorEnv(num_envs=2, trajectory="circle", reset_noise_scale=0.1)


@pytest.mark.parametrize(
    ("seed", "message"),
    [
        ([0, -1], "seed[1] must be None or a whole number >= 0, got -1"),
        ([0, True], "seed[1] must be None or a whole number >= 0, got True"),
        ([0, 1.5], "seed[1] must be None or a whole number >= 0, got 1.5"),
        ([0, "1"], "seed[1] must be None or a whole number >= 0, got '1'"),
        (-1, "seed must be None, a whole number >= 0 or a list of num_envs=2 of them, got -1"),
    ],
)
def test_a_bad_seed_in_the_list_is_refused_before_any_env_is_reseeded(seed, message):
    env, twin = vector_env(), vector_env()
    env.reset(seed=5)
    twin.reset(seed=5)
    with pytest.raises(ValueError, match=exactly(message)):
        env.reset(seed=seed)
    # The next unseeded reset draws what it would have drawn without the refused call.
    np.testing.assert_array_equal(env.reset()[0], twin.reset()[0])
    assert env.np_random.random() == twin.np_random.random()


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (3, "options must be None or a dict, got 3"),
        (0, "options must be None or a dict, got 0"),
        ([], "options must be None or a dict, got []"),
        ("", "options must be None or a dict, got ''"),
        ("reset_mask", "options must be None or a dict, got 'reset_mask'"),
        ({"reset_masks": None}, "options: unknown key(s) ['reset_masks']; valid: ['reset_mask']"),
    ],
)
def test_bad_vector_reset_options_name_the_argument_and_change_nothing(options, message):
    env, twin = vector_env(), vector_env()
    env.reset(seed=5)
    twin.reset(seed=5)
    with pytest.raises(ValueError, match=exactly(message)):
        env.reset(seed=9, options=options)
    assert env.np_random.random() == twin.np_random.random()  # not reseeded with 9 either
    np.testing.assert_array_equal(env.reset()[0], twin.reset()[0])


def test_a_seeded_partial_reset_seeds_the_vector_envs_generator():
    from gymnasium.utils import seeding

    env = vector_env()
    env.reset(seed=0)
    env.reset(seed=3, options={"reset_mask": np.array([False, True])})
    assert env.np_random.random() == seeding.np_random(3)[0].random()


def test_the_single_env_refuses_options_it_would_ignore():
    env = gym.make("PumaTrack-v0")
    with pytest.raises(ValueError, match=exactly("options: unknown key(s) ['bogus']; this env takes none")):
        env.reset(seed=0, options={"bogus": 1})
    for bad in ([1], []):
        with pytest.raises(ValueError, match=exactly(f"options must be None or a dict, got {bad!r}")):
            env.reset(seed=0, options=bad)
    for options in (None, {}):  # what Gymnasium's and SB3's wrappers pass
        env.reset(seed=0, options=options)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"frame_skip": 10**9},
            "frame_skip must be a whole number in [1, 1000] (a control step of at most 1 s of 0.001 s physics "
            "steps), got 1000000000",
        ),
        (
            {"frame_skip": 1001},
            "frame_skip must be a whole number in [1, 1000] (a control step of at most 1 s of 0.001 s physics "
            "steps), got 1001",
        ),
        ({"control_dt": 1e9}, "control_dt must be a finite number in (0, 1] [s], got 1000000000.0"),
        ({"control_dt": 1.001}, "control_dt must be a finite number in (0, 1] [s], got 1.001"),
    ],
)
def test_a_control_step_over_a_second_is_refused_before_its_physics_is_allocated(kwargs, message):
    with pytest.raises(ValueError, match=exactly(message)):
        gym.make("PumaTrack-v0", **kwargs)
    with pytest.raises(ValueError, match=exactly(message)):
        PumaTrackVectorEnv(num_envs=2, **kwargs)


def test_the_longest_control_step_renders_at_one_frame_a_second():
    assert gym.make("PumaTrack-v0", frame_skip=1000).unwrapped.frame_skip == 1000  # the bound itself
    env = gym.make("PumaTrack-v0", control_dt=1.0)
    assert env.unwrapped.frame_skip == 1000
    assert env.unwrapped.metadata["render_fps"] == 1  # round(1 / dt) was 0 for a step of 2 s


class _ResetOnly:  # has reset, is not callable
    def reset(self, trajectories, env_ids=None):
        pass


class _CallOnly:  # is callable, its reset is no method
    reset = None

    def __call__(self, t, q, dq):
        return np.zeros_like(q)


@pytest.mark.parametrize("base", [object(), len, _ResetOnly(), _CallOnly()])
def test_a_residual_base_without_the_protocol_is_refused_when_the_env_is_made(base):
    message = (
        "residual_controller must have reset(trajectories, env_ids=None) and be called as controller(t, q, dq) "
        f"-> tau (puma_env.options.ResidualBase), got {base!r}"
    )
    with pytest.raises(ValueError, match=exactly(message)):
        gym.make("PumaTrack-v0", action_mode="residual", residual_controller=base)


@pytest.mark.parametrize("value", [-1, 0])
def test_a_reward_scale_says_it_must_be_positive(value):
    message = f"reward weight position_scale must be a finite number > 0 [m], got {value}"
    with pytest.raises(ValueError, match=exactly(message)):
        gym.make("PumaTrack-v0", reward_weights={"position_scale": value})


def test_the_sb3_face_refuses_a_bad_seed_and_options_when_given():
    pytest.importorskip("stable_baselines3")
    from puma_env.sb3 import PumaTrackSB3VecEnv

    venv = PumaTrackSB3VecEnv(PumaTrackVectorEnv(num_envs=2))
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match=exactly(f"seed must be a whole number >= 0, got {bad!r}")):
            venv.seed(bad)
    assert venv.seed(3) == [3, 4]
    venv.set_options({"x": 1})
    with pytest.raises(ValueError, match=exactly("options: unknown key(s) ['x']; this env takes none")):
        venv.reset()
    venv.set_options(None)
    assert venv.reset().shape == (2, venv.observation_space.shape[0])


def test_a_refused_first_reset_leaves_the_made_env_usable():
    # Gymnasium's passive checker (on unless the spec disables it) broke the env after one.
    env = gym.make("PumaTrack-v0")
    with pytest.raises(ValueError, match="unknown key"):
        env.reset(options={"typo": 1})
    env.reset(seed=0)
    obs, reward, *_ = env.step(np.zeros(3))
    assert obs.shape == (31,) and np.isfinite(reward)


class _Path:
    """A trajectory object of the user's: the C1 circle's samples, its own duration and space."""

    space = "task"

    def __init__(self, duration, sample=None):
        self.duration = duration
        self.sample = sample or preset("circle").sample


class _NoSpace:
    duration = 5.0
    sample = staticmethod(preset("circle").sample)


def _columns(count):
    circle = preset("circle")
    return lambda t: tuple(np.asarray(s)[..., :count] for s in circle.sample(t))


def _nan_velocity(t):
    p, dp, ddp = preset("circle").sample(t)
    return p, np.where(np.asarray(t)[..., None] >= 2.5, np.nan, dp), ddp


def _arrays_only(t):
    count = len(np.asarray(t))  # a float t: TypeError, len() of unsized object
    return tuple(np.asarray(s).reshape(count, 3) for s in preset("circle").sample(t))


def _floats_only(t):
    if np.ndim(t):
        raise IndexError("floats only,\nplease")
    return preset("circle").sample(t)


SAMPLE_CALLS = "the env calls trajectory.sample(t) with a float t and with arrays of times t; with "
DURATION_RULE = (
    "trajectory.duration must be a finite number in (0, 3600] [s], the longest episode the env tabulates "
    "(an hour of 1 ms control steps: 3.6 million desired states, 0.26 GB), got "
)


@pytest.mark.parametrize(
    ("trajectory", "message"),
    [
        # Before: a NaN time-left in reset's observation, an IndexError, "cannot convert float NaN to
        # integer", an AttributeError, an IndexError, a MemoryError of 745 GiB; a NaN sample read as
        # "infeasible ... the wrist centre nan m from the shoulder".
        (_Path(0.0), DURATION_RULE + "0.0"),
        (_Path(-1.0), DURATION_RULE + "-1.0"),
        (_Path(float("nan")), DURATION_RULE + "nan"),
        (_Path(1e9), DURATION_RULE + "1000000000.0"),
        (_Path("5"), DURATION_RULE + "'5'"),
        (_NoSpace(), "PumaTrack-v0 needs a trajectory with duration, space and sample(t); _NoSpace has no 'space'"),
        (
            _Path(5.0, _columns(2)),
            "trajectory.sample(t) must return (p, dp, ddp), each of shape (5, 3) for 5 times t, got shapes "
            "[(5, 2), (5, 2), (5, 2)]",
        ),
        (
            _Path(5.0, lambda t: "abc"),
            "trajectory.sample(t) must return three arrays of numbers (p, dp, ddp), got 'abc'",
        ),
        (_Path(5.0, _nan_velocity), "trajectory.sample(t) must be finite, got dp=[nan, nan, nan] at t=2.5 s"),
        ("approach", "PumaTrack-v0 tracks task-space trajectories, got space='joint'"),  # a joint preset
        # Before: the object's own TypeError, "len() of unsized object", naming neither the env nor the call.
        (_Path(5.0, _arrays_only), SAMPLE_CALLS + "t=2.5 it raised TypeError: len() of unsized object"),
        (
            _Path(5.0, _floats_only),
            SAMPLE_CALLS + "an array of 5 times t it raised IndexError: floats only, please",
        ),
    ],
    ids=[
        "zero",
        "negative",
        "nan",
        "1e9",
        "string",
        "no-space",
        "2-columns",
        "string-samples",
        "nan-sample",
        "joint",
        "arrays-only",
        "floats-only",
    ],
)
def test_a_trajectory_object_is_checked_when_the_env_is_made(trajectory, message):
    with pytest.raises(ValueError, match=exactly(message)):
        gym.make("PumaTrack-v0", trajectory=trajectory)
    with pytest.raises(ValueError, match=exactly(message)):
        PumaTrackVectorEnv(num_envs=2, trajectory=trajectory)


def test_a_trajectory_object_of_the_bounds_is_taken():
    obs, _ = gym.make("PumaTrack-v0", trajectory=_Path(5.0)).reset(seed=0)
    assert obs[30] == 1.0  # the time left at the start


PAIR = " must be a pair 0 <= low <= high of finite numbers, got "
INERTIA = "inertia_scale_range must be a pair 0.1 <= low <= high <= 10 of finite numbers, got "


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        # Before: each accepted; a string drew 0.637 kg, a bool stood for 1 (payload=True is refused).
        ({"payload_range": "01"}, "payload_range must be a pair (low, high), got '01'"),
        ({"payload_range": (True, 2)}, "payload_range" + PAIR + "(True, 2)"),
        ({"friction_scale_range": (1, "2")}, "friction_scale_range" + PAIR + "(1, '2')"),
        ({"payload_range": (0, 1, 2)}, "payload_range must be a pair (low, high), got (0, 1, 2)"),
        # Before: every episode ended "unstable" at step 0, with MuJoCo's warnings.
        ({"inertia_scale_range": (1e-30, 1e-30)}, INERTIA + "(1e-30, 1e-30)"),
        ({"inertia_scale_range": (1, 1e300)}, INERTIA + "(1, 1e+300)"),
        ({"inertia_scale_range": (1, True)}, INERTIA + "(1, True)"),
    ],
)
def test_each_end_of_a_range_is_checked_as_the_single_value_is(kwargs, message):
    with pytest.raises(ValueError, match=exactly(message)):
        gym.make("PumaTrack-v0", trajectory="circle", **kwargs)
    with pytest.raises(ValueError, match=exactly(message)):
        PumaTrackVectorEnv(num_envs=2, trajectory="circle", **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "single", "start"),
    [
        ({"payload_range": (1e30, 1e30)}, {"payload": 1e30}, "payload_range=(1e+30, 1e+30): with payload 1e+30: "),
        ({"payload_range": (0.0, 20.0)}, {"payload": 20.0}, "payload_range=(0.0, 20.0): with payload 20: "),
        (
            {"friction_scale_range": (1e300, 1e300)},
            {"friction_scale": 1e300},
            "friction_scale_range=(1e+300, 1e+300): with friction_scale 1e+300: ",
        ),
        ({"inertia_scale_range": (1.0, 10.0)}, None, "inertia_scale_range=(1.0, 10.0): with inertia_scale 10: "),
    ],
)
def test_an_end_of_a_range_the_path_is_infeasible_on_is_refused_as_the_single_value(kwargs, single, start):
    # Before: accepted, every episode "unstable" at step 0 (1e30 kg, 1e300 x friction) while payload=1e30
    # and friction_scale=1e300 are refused as infeasible.
    if single is not None:
        with pytest.raises(ValueError, match=r"^infeasible trajectory: "):
            gym.make("PumaTrack-v0", trajectory="circle", **single)
    for make in (PumaTrackEnv, lambda **kw: PumaTrackVectorEnv(num_envs=2, **kw)):
        with pytest.raises(ValueError, match=f"^{re.escape(start)}infeasible trajectory: torque of joint "):
            make(trajectory="circle", **kwargs)


def test_ranges_whose_ends_are_feasible_are_taken():
    ranges = {"payload_range": (0.0, 2.0), "friction_scale_range": (0.0, 1.5), "inertia_scale_range": (0.1, 1.3)}
    env = gym.make("PumaTrack-v0", trajectory="circle", **ranges)
    assert 0.1 <= env.reset(seed=0)[1]["inertia_scale"] <= 1.3
