algorithm: ppo
env:
  trajectory:
    distribution:
      speed:
      - 0.05
      - 0.3
      radius:
      - 0.05
      - 0.25
  frame_skip: 10
  friction_scale: 1.0
  payload: 0.0
  torque_noise_scale: 0.0
  observation_noise_scale: 0.0
  reward_weights:
    position: 1.0
    position_scale: 0.005
    orientation: 1.0
    orientation_scale: 0.03125
    effort: 0.001
    smoothness: 1.0
  reset_noise_scale: 0.001
  max_position_error: 0.3
  action_mode: torque
  residual_scale: 0.1
  residual_controller: osc
  payload_range:
  - 0.0
  - 1.5
  friction_scale_range:
  - 1.0
  - 1.5
  inertia_scale_range: null
  observe_previous_action: true
  observe_error_integral: true
  error_observation_gain: 3.0
  sensors: encoders
  robot_model: seed
sac:
  learning_rate: 0.0003
  learning_rate_schedule: constant
  buffer_size: 300000
  learning_starts: 100
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  target_entropy: auto
  policy_kwargs:
    net_arch:
    - 256
    - 256
    activation: relu
    zero_initial_mean: false
ppo:
  learning_rate: 0.0003
  learning_rate_schedule: linear
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  log_std_init: -2.0
  target_kl: null
  policy_kwargs:
    net_arch:
    - 256
    - 256
    activation: relu
    zero_initial_mean: false
normalize:
  observation: false
  reward: false
  clip_observation: 10.0
  clip_reward: 10.0
total_steps: 1600000
seed: 0
n_envs: 32
vec_env: native
eval_freq: 50000
n_eval_episodes: 6
checkpoint_freq: 200000
save_replay_buffer: true
out_dir: runs/exp/gain3/seed_0
device: cpu
progress_bar: false
max_minutes: 14.0
