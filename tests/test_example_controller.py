"""The user template ``docs/examples/my_controller.py`` follows the rules it teaches: gains as
constructor arguments, one batched sample of the paths per call, torques clipped to the limits, a
fallback at a singular pose."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from controllers import NominalModel
from puma_env import kinematics
from puma_env.trajectories import preset

EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "examples" / "my_controller.py"
LIMITS = NominalModel().torque_limits


@pytest.fixture(scope="module")
def template():
    spec = importlib.util.spec_from_file_location("my_controller_template", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ComputedTorquePD


class Counted:
    """A path that counts its ``sample`` calls."""

    def __init__(self, path) -> None:
        self.path, self.duration, self.space, self.calls = path, path.duration, path.space, 0

    def sample(self, t):
        self.calls += 1
        return self.path.sample(t)


class Hold:
    """A task path that holds one pose at rest."""

    space, duration = "task", 1.0

    def __init__(self, pose: np.ndarray) -> None:
        self.pose = pose

    def sample(self, t):
        shape = (*np.shape(t), 3)
        return np.broadcast_to(self.pose, shape).copy(), np.zeros(shape), np.zeros(shape)


def test_the_gains_are_constructor_arguments(template):
    q, dq, t = np.array([[0.1, 1.0, -1.0]]), np.zeros((1, 3)), np.zeros(1)
    stiff, soft = template(), template(kp=(100.0, 100.0, 100.0), kv=(20.0, 20.0, 20.0))
    for ctrl in (stiff, soft):
        ctrl.reset([preset("blended_circles")])
    assert np.all(soft.kp == 100.0) and np.all(soft.kv == 20.0)
    assert not np.allclose(stiff(t, q, dq), soft(t, q, dq))


def test_the_torques_are_clipped_to_the_limits(template):
    ctrl = template()
    ctrl.reset([preset("circle")])
    tau = ctrl(np.zeros(1), np.array([[1.5, -1.0, 1.0]]), np.zeros((1, 3)))  # far off the circle
    assert np.all(np.abs(tau) <= LIMITS) and ctrl.saturated.any()


def test_a_target_at_a_singular_pose_gives_finite_torques(template):
    ctrl = template()
    reach = sum(NominalModel().link_lengths) + 1e-13  # m: at full reach (within the IK's tolerance)
    ctrl.reset([Hold(np.array([0.0, reach, 0.0]))])  # the arm straight up: q2 = pi/2, J singular
    tau = ctrl(np.zeros(1), np.array([[-1.5, 1.4, 0.1]]), np.zeros((1, 3)))
    assert tau.shape == (1, 3) and np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= LIMITS)


def test_a_batch_on_one_path_samples_it_once_a_call(template):
    path, n = Counted(preset("blended_circles")), 8
    ctrl = template()
    ctrl.reset([path] * n)
    q = np.tile(kinematics.inverse(path.sample(0.0)[0]), (n, 1))
    path.calls = 0
    tau = ctrl(np.full(n, 0.0), q, np.zeros((n, 3)))
    assert tau.shape == (n, 3) and path.calls == 1


def test_a_reset_of_some_envs_changes_only_their_paths(template):
    circle, blended = preset("circle"), preset("blended_circles")
    ctrl = template()
    ctrl.reset([circle, circle])
    ctrl.reset([blended], env_ids=[1])
    q, dq, t = np.tile([0.1, 1.0, -1.0], (2, 1)), np.zeros((2, 3)), np.zeros(2)
    alone = template()
    alone.reset([circle, blended])
    np.testing.assert_allclose(ctrl(t, q, dq), alone(t, q, dq))


def test_the_template_plays_the_single_env_episode_a_video_films():
    """puma-eval films a user's controller in one env: before, it handed ``reset`` the path itself
    and the call one env's t and q, not the protocol's batch of one, and the template raised."""
    from train.evaluation.episodes import Run, play, run_episode
    from train.evaluation.scenarios import SCENARIOS
    from train.evaluation.user_controllers import user_spec

    spec = user_spec(f"{EXAMPLE}:ComputedTorquePD")
    log = run_episode(spec, SCENARIOS["circle"], 0)
    (scored,) = play([spec], [Run(SCENARIOS["circle"], 0)])[spec.name]  # the scorecard's batch
    assert not log.terminated
    np.testing.assert_allclose(log.position_error, scored.position_error, rtol=0, atol=1e-12)
