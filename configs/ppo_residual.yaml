# PPO residual on the observer OSC: the env of configs/sac_residual.yaml (osc_observer + up to 10 %
# of the torque limits, payload 0-2 kg per episode, previous action and pose error integral
# observed, smoothness weight 0.1) with the PPO of configs/ppo_torque.yaml on 32 native vector envs.
# The actor's mean starts at zero, so before training the deterministic policy is the base alone.
# puma-train configs/ppo_residual.yaml --seeds 0
algorithm: ppo
env:
  trajectory: random
  frame_skip: 10
  action_mode: residual
  residual_controller: osc_observer
  residual_scale: 0.1
  payload_range: [0.0, 2.0]
  observe_previous_action: true
  observe_error_integral: true
  reward_weights: {position: 1.0, position_scale: 0.005, orientation: 1.0, orientation_scale: 0.03125,
                   effort: 0.001, smoothness: 0.1}
  reset_noise_scale: 0.001
  max_position_error: 0.3
ppo:
  learning_rate: 3.0e-4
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
  policy_kwargs: {net_arch: [256, 256], activation: relu, zero_initial_mean: true}
normalize: {observation: false, reward: false}
total_steps: 1600000
seed: 0
n_envs: 32
vec_env: native
eval_freq: 50000
n_eval_episodes: 6
checkpoint_freq: 200000
out_dir: runs/ppo_residual
device: cpu
progress_bar: false
max_minutes: 14  # the budget per seed (at most 15 with start and the last save)
