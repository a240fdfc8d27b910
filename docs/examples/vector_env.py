import gymnasium as gym

import puma_env  # noqa: F401

envs = gym.make_vec("PumaTrack-v0", num_envs=64, vectorization_mode="vector_entry_point")
obs, info = envs.reset(seed=0)  # env i is seeded 0 + i, as SyncVectorEnv does
obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
print(obs.shape, info["position_error"].shape)  # (64, 31) (64,)
