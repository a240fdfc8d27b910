import gymnasium as gym

import puma_env  # noqa: F401

# Offscreen frames need MUJOCO_GL=egl (or osmesa) on a machine without a display.
env = gym.make("PumaTrack-v0", render_mode="rgb_array", width=320, height=240)
env.reset(seed=0)
frame = env.render()
print(frame.shape, frame.dtype)  # (240, 320, 3) uint8
