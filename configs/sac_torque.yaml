# SAC in torque mode on the default task (C4, three blended circles, 20 s = 2000 steps at 100 Hz).
# The setup policies/sac_torque was trained with (policies/README.md): reward
# 1 - tanh(|e|/0.05) - 0.1|e_alpha| - 0.001|a|^2 and the scaled observation (the env's defaults),
# gamma 0.98, otherwise SB3's defaults with the buffer bounded to 300k transitions.
# About 30 min at ~85 steps/s: puma-train configs/sac_torque.yaml
env:
  trajectory: blended_circles
  frame_skip: 10
  action_mode: torque
  reward_weights: {position: 1.0, position_scale: 0.05, orientation: 0.1, effort: 0.001}
  reset_noise_scale: 0.001
  max_position_error: 0.3
sac:
  learning_rate: 3.0e-4
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: {net_arch: [256, 256], activation: relu}
total_steps: 150000
seed: 0
n_envs: 1
vec_env: dummy
eval_freq: 10000
n_eval_episodes: 1  # the task is deterministic apart from the reset noise
checkpoint_freq: 25000
save_replay_buffer: true
out_dir: runs/sac_torque
device: cpu
progress_bar: true
