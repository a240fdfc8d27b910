# RL Zoo hyperparameters for TQC (sb3-contrib: SAC with truncated quantile critics) on PumaTrack-v0.
# SAC's setup of configs/zoo/sac.yml plus TQC's defaults (25 quantiles per critic, 2 dropped per
# critic from the top).
#   python -m rl_zoo3.train --algo tqc --env PumaTrack-v0 --gym-packages puma_env -conf configs/zoo/tqc.yml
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
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2, n_quantiles=25)"
