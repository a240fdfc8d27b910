import gymnasium as gym

import puma_env  # noqa: F401
from controllers import make_controller

# The action is added (x residual_scale of the limits) to a base controller's torque.
env = gym.make("PumaTrack-v0", action_mode="residual", residual_controller=make_controller("osc_observer"))
obs, info = env.reset(seed=0)
obs, reward, terminated, truncated, info = env.step(env.action_space.sample() * 0)  # zero residual: the base alone
print(info["torque"])
