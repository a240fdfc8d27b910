"""TabulatedTrajectory: a path's samples at known instants computed once, and the controllers'
trajectory batch gathering them in one step; the same numbers as sampling the path itself."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import make_controller
from controllers.common import TrajectoryBatch
from puma_env.trajectories import TabulatedTrajectory, preset

INSTANTS = np.concatenate(([0.0], np.add.accumulate(np.full(27_000, 0.001))[9::10]))  # the env's clock at 100 Hz


@pytest.mark.parametrize("name", ["blended_circles", "circle", "square", "word"])
def test_samples_at_the_instants_are_the_paths_own(name):
    path = preset(name)
    table = TabulatedTrajectory(path, INSTANTS)
    for t in (0.0, INSTANTS[1], INSTANTS[137], 3.7, -1.0):  # tabulated and not
        for got, expected in zip(table.sample(t), path.sample(t), strict=True):
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)
    times = INSTANTS[[0, 5, 99]]
    for got, expected in zip(table.sample(times), path.sample(times), strict=True):
        np.testing.assert_array_equal(got, expected)  # an array of tabulated instants: the array path itself
    assert table.duration == path.duration and table.space == "task"
    assert table == path and hash(table) == hash(path) and table == TabulatedTrajectory(path, INSTANTS[:3])


def test_a_lookup_returns_a_copy_the_caller_may_change():
    table = TabulatedTrajectory(preset("circle"), INSTANTS)
    p, _, _ = table.sample(0.0)
    p[:] = 99.0
    assert table.sample(0.0)[0][0] != 99.0


def test_samples_of_the_wrong_shape_are_refused():
    with pytest.raises(
        ValueError,
        match=r"^samples must be three \(3, 3\) arrays \(p, dp, ddp\), "
        r"got 3 of shapes \[\(3, 2\), \(3, 3\), \(3, 3\)\]$",
    ):
        TabulatedTrajectory(preset("circle"), INSTANTS[:3], (np.zeros((3, 2)), np.zeros((3, 3)), np.zeros((3, 3))))


@pytest.mark.parametrize("controller", ["osc", "spline_pd"])
def test_a_controller_on_tabulated_paths_gives_the_torques_of_the_paths(controller):
    paths = [preset("blended_circles"), preset("circle"), preset("square")]
    plain, tabulated = make_controller(controller), make_controller(controller)
    plain.reset(paths)
    tabulated.reset([TabulatedTrajectory(p, INSTANTS) for p in paths])
    rng = np.random.default_rng(0)
    for k in (1, 50, 400, 700):  # the circle is over at step 500: its end point held
        t = np.full(3, INSTANTS[k])
        q = rng.uniform(-0.5, 0.5, (3, 3)) + np.array([0.1, 1.0, -1.0])
        dq = rng.uniform(-0.1, 0.1, (3, 3))
        np.testing.assert_allclose(tabulated(t, q, dq), plain(t, q, dq), rtol=1e-12, atol=1e-9)


def test_the_batch_gathers_every_env_at_its_own_instant():
    paths = [TabulatedTrajectory(preset(n), INSTANTS) for n in ("blended_circles", "circle", "word")]
    batch = TrajectoryBatch(paths, lambda p: p)
    t = INSTANTS[[10, 600, 3]]  # each env at its own step (an ended env stays where it ended)
    for got, k in zip(zip(*batch.sample(t), strict=True), range(3), strict=True):
        for g, e in zip(got, paths[k].trajectory.sample(float(t[k])), strict=True):
            np.testing.assert_allclose(g, e, rtol=0, atol=1e-15)


def test_per_env_gains_give_each_env_the_torque_of_its_own_controller():
    from dataclasses import replace

    paths = [preset("circle")] * 3
    scales = (0.5, 1.0, 2.0)
    swept = make_controller("osc")
    base = swept.config
    swept.set_env_gains([np.multiply(s, base.kp) for s in scales], [np.multiply(s, base.kv) for s in scales])
    swept.reset(paths)
    t, q, dq = np.full(3, 0.5), np.tile([0.1, 1.0, -1.0], (3, 1)), np.zeros((3, 3))
    tau = swept(t, q, dq)
    for k, s in enumerate(scales):
        alone = type(swept)(replace(base, kp=tuple(np.multiply(s, base.kp)), kv=tuple(np.multiply(s, base.kv))))
        alone.reset(paths[k])
        np.testing.assert_array_equal(tau[k], alone(0.5, q[k], dq[k]))
    with pytest.raises(ValueError, match=r"^set_env_gains gave gains for 3 envs, the call has 2$"):
        swept.reset(paths[:2])
        swept(t[:2], q[:2], dq[:2])
    with pytest.raises(ValueError, match=r"^kp must be a list of 3 finite numbers >= 0 \[1/s\^2\]; negative gain -1.0"):
        swept.set_env_gains([[1.0, 1.0, -1.0]], [[1.0, 1.0, 1.0]])
