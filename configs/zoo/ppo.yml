# RL Zoo hyperparameters for PPO on PumaTrack-v0 (rl_zoo3's format: one entry per env id).
# The PPO hyperparameters of configs/ppo_torque.yaml (puma-train) on the env's defaults (torque
# mode, C4, 100 Hz, the default reward): 32 envs (RL Zoo's DummyVecEnv of single envs, not the
# native batch), rollouts of 64 steps per env, minibatches of 512, 10 epochs, gamma 0.98,
# lambda 0.95, initial log-std -2, 256 x 256 ReLU networks (SB3's PPO default is Tanh), the learning
# rate decayed linearly.
#   python -m rl_zoo3.train --algo ppo --env PumaTrack-v0 --gym-packages puma_env -conf configs/zoo/ppo.yml
# With normalize: true RL Zoo saves the statistics as PumaTrack-v0/vecnormalize.pkl beside the model,
# and puma-eval --policy applies them.
PumaTrack-v0:
  n_timesteps: !!float 1.5e6
  policy: MlpPolicy
  n_envs: 32
  normalize: false
  learning_rate: lin_3e-4
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.0, net_arch=[256, 256], activation_fn=nn.ReLU)"
