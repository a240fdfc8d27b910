# Residual SAC: torque = OSC (seed gains, no friction model) + action * 10 % of the limits,
# trained with a payload of 0-2 kg drawn per episode; the same SAC as configs/sac_torque.yaml
# except the reward's position scale: OSC already tracks to ~1 mm, where 1 - tanh(|e| / 0.05 m) is
# flat; a 5 mm scale gives the residual a gradient at sub-millimetre errors (a first run with
# 0.05 m reached 0.43 mm after 40k steps, this one 0.33 mm after 20k).
# puma-train configs/sac_residual.yaml
env:
  trajectory: blended_circles
  frame_skip: 10
  action_mode: residual
  residual_controller: osc
  residual_scale: 0.1
  payload_range: [0.0, 2.0]
  reward_weights: {position: 1.0, position_scale: 0.005, orientation: 0.1, effort: 0.001}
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
total_steps: 100000
seed: 0
n_envs: 1
vec_env: dummy
eval_freq: 10000
n_eval_episodes: 1
checkpoint_freq: 25000
save_replay_buffer: true
out_dir: runs/sac_residual_fine
device: cpu
progress_bar: true
