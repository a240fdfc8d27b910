# RL Zoo hyperparameters for SAC on PumaTrack-v0 (rl_zoo3's format: one entry per env id).
# The SAC hyperparameters of configs/sac_torque.yaml (puma-train) but a constant learning rate, on
# the env's defaults (torque mode, C4, 100 Hz, the default reward): 16 envs (RL Zoo's DummyVecEnv of
# single envs, not the native batch; with one env the same steps made the result worse), gamma 0.98,
# 5000 random steps before learning, the buffer bounded to 300k transitions, SB3's defaults otherwise.
#   python -m rl_zoo3.train --algo sac --env PumaTrack-v0 --gym-packages puma_env -conf configs/zoo/sac.yml
# The policy is saved unnormalized (no VecNormalize), so puma-eval --policy scores it as it is.
PumaTrack-v0:
  n_timesteps: !!float 1.5e5
  policy: MlpPolicy
  n_envs: 16
  learning_rate: !!float 3e-4
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[256, 256])"
