import gymnasium as gym

import puma_env  # noqa: F401  (registers PumaTrack-v0)

env = gym.make("PumaTrack-v0", trajectory="blended_circles")  # C4, the default task
obs, info = env.reset(seed=0)
obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
info["position_error"], info["torque"], info["saturated"]  # [m], [Nm], bool per joint
