"""Analytic controllers of the planar PUMA: operational space control (OSC), the sheet's
Jacobian-transpose law, joint-space splines with PD, computed torque and model predictive control
(MPC), all on the controllers' own nominal model, over a batch of N envs (q, dq of shape (N, 3);
one env's (3,) works too). ``make_controller(name)`` builds one from its shipped config
(``CONTROLLER_NAMES`` lists the names).

Drive one in the env like this (``env = gym.make("PumaTrack-v0")``):

    ctrl = make_controller("osc")
    obs, info = env.reset(seed=0); ctrl.reset(env.unwrapped.trajectory)
    tau = ctrl(info["time"], info["q"], info["dq"])  # joint torques [Nm]
    env.step(torques_to_action(tau, env.unwrapped.torque_limits))
"""

from controllers.base import TorqueController, torques_to_action
from controllers.computed_torque import ComputedTorqueController
from controllers.config import (
    CONFIG_TYPES,
    SEED_KP,
    SEED_KV,
    ComputedTorqueConfig,
    ControllerConfig,
    JTConfig,
    MPCConfig,
    OSCConfig,
    OSCObserverConfig,
    SplinePDConfig,
    load_controller_config,
)
from controllers.factory import CONFIG_DIR, CONTROLLER_NAMES, ControllerName, make_controller
from controllers.jacobian_transpose import JacobianTransposeController
from controllers.mpc import MPCController
from controllers.nominal import DEFAULT_FRICTION_SMOOTHING, NominalModel
from controllers.observer import MomentumObserver, ObserverOSC
from controllers.osc import OperationalSpaceController, damped_inverse, damped_task_inertia
from controllers.spline_pd import JointSplineController, task_to_joint_spline
from puma_env.kinematics import wrap_angle

__all__ = [
    "CONFIG_DIR",
    "CONFIG_TYPES",
    "CONTROLLER_NAMES",
    "DEFAULT_FRICTION_SMOOTHING",
    "SEED_KP",
    "SEED_KV",
    "ComputedTorqueConfig",
    "ComputedTorqueController",
    "ControllerConfig",
    "ControllerName",
    "JTConfig",
    "JacobianTransposeController",
    "JointSplineController",
    "MPCConfig",
    "MPCController",
    "MomentumObserver",
    "NominalModel",
    "OSCConfig",
    "OSCObserverConfig",
    "ObserverOSC",
    "OperationalSpaceController",
    "SplinePDConfig",
    "TorqueController",
    "damped_inverse",
    "damped_task_inertia",
    "load_controller_config",
    "make_controller",
    "task_to_joint_spline",
    "torques_to_action",
    "wrap_angle",
]
