"""``puma-eval --video``: a GIF (or MP4) of one rollout, rendered offscreen."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import puma_env
from puma_env.files import atomic_write_bytes
from puma_env.rendering import RenderingUnavailable, check_render_mode
from train.evaluation.episodes import env_kwargs, run_episode
from train.evaluation.progress import Progress
from train.evaluation.scenarios import Scenario
from train.evaluation.specs import ControllerSpec, UsageError

VIDEO_FPS = 25
VIDEO_SIZE = (320, 240)


def check_video_path(path: Path) -> str:
    """The video's suffix (.gif or .mp4), or UsageError when it cannot be written."""
    suffix = path.suffix.lower()
    if path.name.lower() in (".gif", ".mp4"):  # a bare suffix is a hidden file's name, with no suffix
        raise UsageError(f"--video {path}: the file needs a name before {path.name}, e.g. video{path.name}")
    if suffix not in (".gif", ".mp4"):
        raise UsageError(f"--video {path}: the file must end in .gif or .mp4")
    if importlib.util.find_spec("imageio") is None:
        raise UsageError(f"--video {path}: needs imageio (pip install 'puma-env[plot]')")
    if suffix == ".mp4" and not any(importlib.util.find_spec(m) for m in ("imageio_ffmpeg", "av")):
        raise UsageError(f"--video {path}: MP4 needs imageio-ffmpeg or av (pip install imageio-ffmpeg); .gif works")
    try:  # choosing a backend (MUJOCO_GL) is the caller's call
        check_render_mode("rgb_array")
    except RenderingUnavailable as error:
        raise UsageError(f"--video {path}: {error}") from None
    return suffix


def video_scenario(scenario: Scenario) -> Scenario:
    """What ``--video`` films of a scenario: the scenario, or a path set's first path."""
    return (scenario.path_scenarios() or (scenario,))[0]


def write_video(
    path: Path, spec: ControllerSpec, scenario: Scenario, seed: int, model: Any = None, progress: Progress | None = None
) -> Path:
    """A GIF (or MP4, when imageio has an ffmpeg backend) of one rollout at 25 fps, 320 x 240."""
    import imageio.v3 as iio

    suffix = check_video_path(path)
    frames: list[np.ndarray] = []
    probe = gym.make(puma_env.ENV_ID, **env_kwargs(spec, scenario))
    control_rate = 1.0 / probe.unwrapped.dt
    probe.close()
    every = max(1, round(control_rate / VIDEO_FPS))
    if progress is not None:
        progress.task(f"video: {spec.name} on {scenario.name}")
    run_episode(
        spec, scenario, seed, model=model, frames=frames, frame_every=every, frame_size=VIDEO_SIZE, progress=progress
    )
    if suffix == ".gif":
        # duration per frame in ms; loop=0 repeats forever
        data = iio.imwrite("<bytes>", np.stack(frames), extension=".gif", duration=1000 / VIDEO_FPS, loop=0)
    else:
        try:
            data = iio.imwrite("<bytes>", np.stack(frames), extension=".mp4", fps=VIDEO_FPS)
        except Exception as error:  # imageio raises various types when no ffmpeg/pyav backend is installed
            raise UsageError(
                f"--video {path}: cannot write MP4 ({error}); install imageio-ffmpeg or use .gif"
            ) from None
    return atomic_write_bytes(path, data)
