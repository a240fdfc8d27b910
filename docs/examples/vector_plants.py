from puma_env.vector import PumaTrackVectorEnv

# Three plants side by side in one batch: nominal, +1 kg at the tip, the course simulator.
envs = PumaTrackVectorEnv(num_envs=3, plant=["default", "default", "pumasim"], payload=[0.0, 1.0, 0.0])
obs, info = envs.reset(seed=0)
obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
print(info["payload"], reward.shape)
