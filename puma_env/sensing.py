"""What the robot measures of its tip (the env's ``sensors`` and ``robot_model``, see its docstring).

With encoders only, the robot knows its tip through its own kinematic model: the measured q, dq
through the robot model's chain. With a tracker it measures the true tip. Where every plant of the
batch has the robot model's geometry, the encoders' view is the true tip to the digit, and the env
computes it once.
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from puma_env.observation import Tracking, track
from puma_env.plants import PlantSet
from puma_env.robot_model import RobotModelName, robot_kinematics


def takes_tip(controller: Any) -> bool:
    """Whether ``controller(t, q, dq, tip_pose=..., tip_velocity=...)`` is a call it takes: the
    protocol's optional keywords, by name or through ``**kwargs`` (a controller that hands them on)."""
    try:
        parameters = inspect.signature(controller).parameters
    except (TypeError, ValueError):
        return False
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values()):
        return True
    return "tip_pose" in parameters and "tip_velocity" in parameters


class Sensing:
    """The robot's view of its tip over a batch (``sensors`` "encoders" or "encoders+tracker")."""

    def __init__(self, tracker: bool, robot_model: RobotModelName, plants: PlantSet) -> None:
        self.tracker = tracker
        self.robot = robot_kinematics(robot_model)
        self.sees_truth = tracker or all((*g.lengths, *g.offsets.tolist()) == self.robot.key for g in plants.geometries)
        self._plants = plants
        self._handed: dict[int, bool] = {}  # takes_tip of each controller asked about, by id

    def view(self, true: Tracking, q: np.ndarray, dq: np.ndarray, desired: np.ndarray) -> Tracking:
        """The tip and its errors as the robot measures them, given the ``true`` ones of the rows q, dq."""
        return true if self.sees_truth else self._encoders(q, dq, desired)

    def tip(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The measured tip pose and velocity (N, 3) of every env of the batch at q, dq (N, 3)."""
        rest = np.zeros((len(q), 9))
        seen = self._plants.track(slice(None), q, dq, rest) if self.sees_truth else self._encoders(q, dq, rest)
        return seen.x, seen.dx

    def keywords(self, controller: Any, q: np.ndarray, dq: np.ndarray, single: bool) -> dict[str, np.ndarray]:
        """What ``controller`` is handed beside t, q, dq: with a tracker, if its call takes them
        (``takes_tip``, looked up once per controller), ``tip_pose`` and ``tip_velocity`` (row 0's
        for the ``single`` env), else nothing."""
        if not self.tracker:
            return {}
        if id(controller) not in self._handed:
            self._handed[id(controller)] = takes_tip(controller)
        if not self._handed[id(controller)]:
            return {}
        pose, velocity = self.tip(q.copy(), dq.copy())
        return (
            {"tip_pose": pose[0], "tip_velocity": velocity[0]}
            if single
            else {"tip_pose": pose, "tip_velocity": velocity}
        )

    def _encoders(self, q: np.ndarray, dq: np.ndarray, desired: np.ndarray) -> Tracking:
        return track(q + self.robot.offsets, dq, desired, self.robot.lengths)
