import gymnasium as gym

import puma_env  # noqa: F401
from puma_env.trajectories.sampler import PathDistribution

env = gym.make("PumaTrack-v0", trajectory="random")  # a new feasible path at every reset
for seed in range(3):
    env.reset(seed=seed)
    print(type(env.unwrapped.trajectory).__name__, round(env.unwrapped.trajectory.duration, 2))
wide = gym.make("PumaTrack-v0", trajectory=PathDistribution(speed=(0.05, 0.3), radius=(0.05, 0.25)))
