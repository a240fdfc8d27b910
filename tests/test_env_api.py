"""PumaTrack-v0 as a Gymnasium or SB3 user meets it beyond the step: the render size's checks,
copies and pickles of an env, use after ``close``, the vector env's seeds, and the docstring's
observation and info tables against what the env returns."""

from __future__ import annotations

import copy
import pickle
import re

import gymnasium as gym
import numpy as np
import pytest
from messages import exactly
from twins import NOISY, assert_same_outputs, assert_untouched

from puma_env.env import PumaTrackEnv
from puma_env.vector import PumaTrackVectorEnv


@pytest.mark.parametrize("make", [PumaTrackEnv, lambda **kw: PumaTrackVectorEnv(num_envs=2, **kw)])
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"width": 0}, "width must be a whole number >= 1, got 0"),
     ({"width": -5}, "width must be a whole number >= 1, got -5"),
     ({"width": 1.5}, "width must be a whole number >= 1, got 1.5"),
     ({"width": "640"}, "width must be a whole number >= 1, got '640'"),
     ({"height": float("nan")}, "height must be a whole number >= 1, got nan"),
     ({"height": None}, "height must be a whole number >= 1, got None")],
)  # fmt: skip
def test_a_bad_render_size_is_refused_when_the_env_is_made(make, kwargs, message):
    # Before: 0 rendered empty frames, 1.5 one pixel wide, -5 blamed the OpenGL backend at the first frame.
    with pytest.raises(ValueError, match=exactly(message)):
        make(**kwargs)


def _stepped(env, seed=0):
    env.reset(seed=seed)
    env.step(np.full(env.action_space.shape, 0.1, np.float32))
    return env


def _same_next_steps(env, twin, steps=3):
    for k in range(steps):
        action = np.full(env.action_space.shape, 0.05 * k - 0.1, np.float32)
        assert_same_outputs(env.step(action), twin.step(action))


@pytest.mark.parametrize("copy_of", [copy.deepcopy, lambda env: pickle.loads(pickle.dumps(env))])
@pytest.mark.parametrize(
    "make", [lambda: PumaTrackEnv(**NOISY), lambda: PumaTrackVectorEnv(num_envs=2, **NOISY)], ids=["single", "vector"]
)
def test_a_copy_or_pickle_continues_the_episode_on_its_own(make, copy_of):
    # Before: TypeError, cannot pickle 'mujoco._rollout.Rollout' object (the physics' thread pool).
    env, twin = _stepped(make()), _stepped(make())
    clone = copy_of(env)
    _same_next_steps(clone, twin)
    assert_untouched(env, _stepped(make()))  # stepping the copy left the original where it was
    clone.close()
    env.close()


def _run(env, steps=7):
    """Every output of ``reset(seed=0)`` and ``steps`` steps after it (across the episode ends of
    ``max_episode_steps=3``: the vector env's autoreset, the single env's own reset)."""
    outputs = [env.reset(seed=0)]
    for k in range(steps):
        out = env.step(np.full(env.action_space.shape, 0.05 * k - 0.1, np.float32))
        outputs.append(out)
        if np.ndim(out[2]) == 0 and (out[2] or out[3]):
            outputs.append(env.reset())
    return outputs


@pytest.mark.parametrize(
    "copy_of", [copy.deepcopy, lambda env: pickle.loads(pickle.dumps(env))], ids=["copy", "pickle"]
)
@pytest.mark.parametrize("trajectory", ["circle", "random"])
@pytest.mark.parametrize(
    "make",
    [lambda **kw: gym.make("PumaTrack-v0", **kw), lambda **kw: gym.make_vec("PumaTrack-v0", num_envs=2, **kw)],
    ids=["single", "vector"],
)
def test_a_copy_or_pickle_resets_and_steps_as_the_original(make, trajectory, copy_of):
    # Before: IndexError, list assignment index out of range, at the copy's reset (or its autoreset):
    # the core found a fixed path's table by the path's id, which a copy's path does not keep.
    env = make(trajectory=trajectory, max_episode_steps=3, **NOISY)
    env.reset(seed=0)
    clone = copy_of(env)
    for out, twin_out in zip(_run(clone), _run(env), strict=True):
        if len(out) == 2:  # a reset: (obs, info)
            out, twin_out = (out[0], 0, 0, 0, out[1]), (twin_out[0], 0, 0, 0, twin_out[1])
        assert_same_outputs(out, twin_out)
    clone.close()
    env.close()


@pytest.mark.parametrize("make", [PumaTrackEnv, lambda: PumaTrackVectorEnv(num_envs=2)], ids=["single", "vector"])
def test_an_env_steps_after_close_as_before(make):
    # close() frees the physics' thread pool; a later step makes a new one (as Gymnasium's MuJoCo
    # envs, whose close frees only the renderer, go on stepping). Before: AttributeError on None.
    env, twin = _stepped(make()), _stepped(make())
    env.close()
    env.close()  # twice: nothing to free the second time
    _same_next_steps(env, twin)
    env.close()


@pytest.mark.needs_egl
def test_a_rendering_env_copies_and_its_copy_renders_the_same_frame():
    # Before: ValueError, ctypes objects containing pointers cannot be pickled (the OpenGL context).
    # The vector env renders through the same CheckedRenderer.
    env = _stepped(PumaTrackEnv(render_mode="rgb_array", width=32, height=24))
    env.model.vis.quality.offsamples = 0  # no multisampling: cheaper with software OpenGL
    frame = np.asarray(env.render())
    clone = copy.deepcopy(env)
    np.testing.assert_array_equal(np.asarray(clone.render()), frame)
    clone.close()
    env.close()


@pytest.mark.needs_egl
@pytest.mark.parametrize(
    "make", [PumaTrackEnv, lambda **kw: PumaTrackVectorEnv(num_envs=1, **kw)], ids=["single", "vector"]
)
def test_a_frame_larger_than_the_xmls_offscreen_buffer_is_drawn_whole(make):
    # The XML's offscreen buffer is 640 x 480; before, a 1280 x 960 frame drew only its lower-left
    # quarter and left the rest black. The buffer grows to the frame, as Gymnasium's MuJoCo envs do.
    env = make(render_mode="rgb_array", width=1280, height=960)
    env.reset(seed=0)
    frame = np.asarray(env.render()).reshape(960, 1280, 3)
    env.close()
    black = (frame == 0).all(axis=-1)
    assert black.mean() < 0.05 and not black[:480].all(axis=1).any()  # no black band at the top


@pytest.mark.parametrize("seed", [1.5, True, "7", np.float64(3.0)])
def test_a_vector_seed_that_is_neither_an_int_nor_a_list_is_refused(seed):
    # Before: TypeError, 'float' object is not iterable (and the same for a bool).
    vec = PumaTrackVectorEnv(num_envs=2)
    message = f"seed must be None, a whole number >= 0 or a list of num_envs=2 of them, got {seed!r}"
    with pytest.raises(ValueError, match=exactly(message)):
        vec.reset(seed=seed)


@pytest.mark.parametrize(
    ("weights", "bound"),
    [({"position": 1e308, "orientation": 1e308}, "the highest, position + orientation, is inf"),
     ({"smoothness": 1e308}, "the lowest, -3 effort - 12 smoothness, is -inf")],
)  # fmt: skip
def test_reward_weights_whose_reward_bound_overflows_are_refused(weights, bound):
    # Before: accepted, and the rewards came out inf (and NaN where the two overflowing sides met).
    message = f"reward weights must keep every step's reward finite, but {bound}"
    with pytest.raises(ValueError, match=exactly(message)):
        PumaTrackEnv(reward_weights=weights)


def _residual(**kwargs):
    from controllers import OperationalSpaceController

    return {"action_mode": "residual", "residual_controller": OperationalSpaceController(), **kwargs}


@pytest.mark.parametrize("make", [PumaTrackEnv, lambda **kw: PumaTrackVectorEnv(num_envs=2, **kw)])
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"observation_noise_scale": 1e306}, "observation_noise_scale must be a finite number in [0, 5], got 1e+306"),
     ({"observation_noise_scale": 1e308}, "observation_noise_scale must be a finite number in [0, 5], got 1e+308"),
     ({"reset_noise_scale": 1e300}, "reset_noise_scale must be a finite number in [0, 3.14159], got 1e+300"),
     ({"reset_noise_scale": 1e308}, "reset_noise_scale must be a finite number in [0, 3.14159], got 1e+308"),
     ({"reset_noise_scale": 3.2}, "reset_noise_scale must be a finite number in [0, 3.14159], got 3.2"),
     ({"reset_noise_scale": -0.1}, "reset_noise_scale must be a finite number in [0, 3.14159], got -0.1"),
     (_residual(residual_scale=1e307), "residual_scale must be a finite number in [0, 2], got 1e+307"),
     ({"torque_noise_scale": 1e10}, "torque_noise_scale must be a finite number in [0, 1], got 10000000000.0"),
     ({"torque_noise_scale": 1.5}, "torque_noise_scale must be a finite number in [0, 1], got 1.5")],
)  # fmt: skip
def test_a_scale_too_large_for_finite_output_is_refused(make, kwargs, message):
    # Before: observation_noise_scale=1e308 put inf in the observation, reset_noise_scale=1e308 raised
    # NumPy's OverflowError at reset (1e300 started the arm 1e300 rad off), and residual_scale=1e307
    # made NaN torques (0 x inf) that info handed out; torque_noise_scale had no bound (1e10 was taken).
    with pytest.raises(ValueError, match=exactly(message)):
        make(**kwargs)


def test_a_torque_noise_too_large_for_one_env_of_a_batch_names_it():
    message = "torque_noise_scale must be a finite number in [0, 1], got 2.0 (env 1)"
    with pytest.raises(ValueError, match=exactly(message)):
        PumaTrackVectorEnv(num_envs=2, torque_noise_scale=[0.5, 2.0])


@pytest.mark.parametrize("make", [PumaTrackEnv, lambda **kw: PumaTrackVectorEnv(num_envs=2, **kw)])
@pytest.mark.parametrize(
    "kwargs",
    [
        {"observation_noise_scale": 5.0},
        {"reset_noise_scale": np.pi},
        _residual(residual_scale=2.0),
        {"torque_noise_scale": 1.0},
    ],
    ids=["observation_noise", "reset_noise", "residual", "torque_noise"],
)
def test_the_largest_accepted_scales_keep_the_output_finite(make, kwargs):
    env = make(**kwargs)
    outputs = [env.reset(seed=0)[0]]
    for _ in range(5):
        obs, reward, _, _, info = env.step(np.ones(env.action_space.shape))
        outputs += [obs, reward, info["torque"], info["q"], info["dq"], info["x"]]
    assert all(np.isfinite(value).all() for value in outputs)
    env.close()


@pytest.mark.parametrize("action", ["abc", [0.0, 0.0, "a"], [0.0, None, 0.0], np.full(3, 1j), {"a": 1}])
def test_an_action_that_is_not_real_numbers_is_refused_by_name(action):
    # Before: numpy's own words ("could not convert string to float: 'a'"), a TypeError for a
    # mapping, and a complex action was stepped with its imaginary part dropped.
    env, vec = PumaTrackEnv(), PumaTrackVectorEnv(num_envs=1)
    env.reset(seed=0)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=exactly(f"action must be real numbers, got {action!r}")):
        env.step(action)
    with pytest.raises(ValueError, match=exactly(f"actions must be real numbers, got {[action]!r}")):
        vec.step([action])


def _doc_section(heading: str) -> str:
    return re.split(r"^\s*# ", PumaTrackEnv.__doc__.split(f"# {heading}\n")[1], flags=re.M)[0]


def test_the_docstring_info_list_is_what_reset_and_step_return():
    listed = re.findall(r"``(\w+)``", _doc_section("Info"))
    env = PumaTrackEnv()
    _, reset_info = env.reset(seed=0)
    step_info = env.step(np.zeros(3))[4]
    assert sorted(listed) == sorted(reset_info) == sorted(step_info)


def _table_scales() -> dict[tuple[int, int], list[float]]:
    """(first, last) index -> the scales of the observation table's rows, as numbers (g = 1)."""
    rows = re.findall(r"^\s*\| (\d+)(?:-(\d+))?\s*\|[^|]+\| ([^|]+) \|", _doc_section("Observation space"), re.M)
    out = {}
    for first, last, scale in rows:
        numbers = re.findall(r"(\d+(?:\.\d+)?)(?: g)?(?:,|$)", scale.replace(", clipped to ±5", "").strip())
        out[int(first), int(last or first)] = [float(x) for x in numbers]
    return out


def test_the_docstring_observation_table_is_what_the_env_observes():
    env = PumaTrackEnv(observe_previous_action=True, observe_error_integral=True)
    env.reset(seed=0)
    action = np.array([0.3, -2.0, 0.1])
    obs, _, _, _, info = env.step(action)
    p, v, a = (np.asarray(s, float) for s in env.trajectory.sample(info["time"]))
    x, x_d, origin = info["x"], info["x_desired"], np.array([0.6, 0.35, 0.0])
    error = x - x_d
    raw = [np.sin(info["q"]), np.cos(info["q"]), info["dq"], x - origin, info["dx_measured"], p - origin, v, a,
           error, info["dx_measured"] - v, [1.0 - info["time"] / env.trajectory.duration], action.clip(-1, 1),
           error * env.dt]  # fmt: skip
    table = _table_scales()
    assert list(table) == [(3 * k, 3 * k + 2) for k in range(10)] + [(30, 30), (31, 33), (34, 36)]
    assert obs.shape == (37,) and np.abs(obs[24:30]).max() < 5.0  # the clip at ±5 is not reached here
    np.testing.assert_allclose(p, x_d, rtol=0, atol=1e-12)
    for ((first, last), scales), entries in zip(table.items(), raw, strict=True):
        np.testing.assert_allclose(obs[first : last + 1], np.multiply(scales, entries), rtol=1e-9, atol=1e-12)


def test_a_vector_seed_list_may_hold_numpy_integers_as_a_single_seed_may():
    # Before: gymnasium's "Seed must be a python integer" for np.arange(n), while np.int64(0) passed.
    vec = PumaTrackVectorEnv(num_envs=3)
    expected = vec.reset(seed=[0, 1, 2])[0]
    np.testing.assert_array_equal(vec.reset(seed=np.arange(3))[0], expected)
    np.testing.assert_array_equal(vec.reset(seed=np.int64(0))[0], expected)


@pytest.mark.parametrize("sensors", [np.array(["encoders", "encoders+tracker"]), np.array("encoders"), ["encoders"]])
def test_sensors_that_are_not_a_name_are_refused_in_the_one_wording(sensors):
    # Before: an array of two names failed with numpy's "truth value of an array ... is ambiguous",
    # and a 0-d array passed and was kept as the env's ``sensors``.
    with pytest.raises(
        ValueError, match=exactly(f"sensors must be one of ['encoders', 'encoders+tracker'], got {sensors!r}")
    ):
        PumaTrackEnv(sensors=sensors)


def test_a_residual_controller_without_residual_mode_is_refused():
    # Before: the env ran in torque mode, silently ignoring the controller the user meant to build on.
    from controllers import OperationalSpaceController

    message = "residual_controller is used only with action_mode='residual', got action_mode='torque'"
    with pytest.raises(ValueError, match=exactly(message)):
        PumaTrackEnv(residual_controller=OperationalSpaceController())


@pytest.mark.parametrize("make", [PumaTrackEnv, lambda **kw: PumaTrackVectorEnv(num_envs=2, **kw)])
def test_a_frame_skip_that_disagrees_with_control_dt_is_refused(make):
    # Before: control_dt won silently, and a bad frame_skip beside it was not even checked.
    message = "frame_skip=5 and control_dt=0.02 s disagree (0.02 s is 20 physics steps of 0.001 s); give one of them"
    with pytest.raises(ValueError, match=exactly(message)):
        make(frame_skip=5, control_dt=0.02)
    with pytest.raises(ValueError, match=exactly("frame_skip must be a whole number >= 1, got 'x'")):
        make(frame_skip="x", control_dt=0.02)
    assert make(frame_skip=20, control_dt=0.02).frame_skip == 20  # the two agree
    assert make(control_dt=0.02).frame_skip == 20  # frame_skip left at its default


@pytest.mark.parametrize(
    "make",
    [PumaTrackEnv, lambda **kw: PumaTrackVectorEnv(num_envs=2, **kw), lambda **kw: gym.make("PumaTrack-v0", **kw)],
    ids=["single", "vector", "gym.make"],
)
def test_an_explicit_frame_skip_equal_to_the_default_still_disagrees_with_control_dt(make):
    # Before: frame_skip=10 read as "not given", so control_dt=0.02 won silently (20 physics steps).
    message = "frame_skip=10 and control_dt=0.02 s disagree (0.02 s is 20 physics steps of 0.001 s); give one of them"
    with pytest.raises(ValueError, match=exactly(message)):
        make(frame_skip=10, control_dt=0.02)
    assert make(frame_skip=10, control_dt=0.01).unwrapped.frame_skip == 10  # the two agree
    for kwargs in ({}, {"frame_skip": None}):  # not given: 10 physics steps
        env = make(**kwargs).unwrapped
        assert type(env.frame_skip) is int and env.frame_skip == 10 and env.dt == pytest.approx(0.01)


class RecordingController:
    """A residual base that remembers the path it was reset with and applies no torque."""

    def __init__(self):
        self.trajectory = None

    def reset(self, trajectory, env_ids=None):
        self.trajectory = trajectory

    def __call__(self, t, q, dq):
        return np.zeros(np.shape(q))


def test_envs_made_with_one_residual_controller_each_follow_their_own_path():
    # gym.make_vec's "sync" mode and SB3's DummyVecEnv hand every env the same keyword arguments.
    # Before: the envs shared the controller, so all but the last reset one got base torques for
    # another env's path (OSC on three random paths: 0.3 m off, where each alone stays under 1 mm).
    base = RecordingController()
    envs = gym.make_vec(
        "PumaTrack-v0", num_envs=3, vectorization_mode="sync", trajectory="random", action_mode="residual",
        residual_controller=base,
    )  # fmt: skip
    envs.reset(seed=0)
    singles = [env.unwrapped for env in envs.envs]
    assert singles[0].residual_controller is base  # the first env steps with the object it was given
    assert len({id(env.residual_controller) for env in singles}) == 3  # the others with copies of it
    for env in singles:
        assert env.residual_controller.trajectory.trajectory is env.trajectory
    envs.close()


def test_the_defaults_of_the_env_options_are_the_signatures_alone():
    # Before: EnvOptions repeated every default of the two signatures, and neither face used them.
    import inspect
    from dataclasses import MISSING, fields

    from puma_env.options import EnvOptions

    assert all(field.default is MISSING and field.default_factory is MISSING for field in fields(EnvOptions))
    defaults = inspect.signature(PumaTrackEnv).parameters
    expected = EnvOptions(**{field.name: defaults[field.name].default for field in fields(EnvOptions)})
    assert PumaTrackEnv().options == PumaTrackVectorEnv(num_envs=2).options == expected
