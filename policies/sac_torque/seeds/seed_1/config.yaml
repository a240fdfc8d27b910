algorithm: sac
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
  payload_range: null
  friction_scale_range: null
  observe_previous_action: true
  observe_error_integral: true
  error_observation_gain: 1.0
sac:
  learning_rate: 0.0003
  learning_rate_schedule: linear
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.98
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
total_steps: 480000
seed: 1
n_envs: 16
vec_env: native
eval_freq: 5000
n_eval_episodes: 6
checkpoint_freq: 25000
save_replay_buffer: true
out_dir: runs/sac_torque/seed_1
device: cpu
progress_bar: false
max_minutes: 29.0
