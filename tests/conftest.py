"""Shared test setup: headless MuJoCo rendering must be chosen before mujoco is imported."""

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="module")
def circles():
    """The lab's C4 path: three circles with parabolic blends."""
    from puma_env.trajectories import preset  # after MUJOCO_GL is set

    return preset("blended_circles")
