# SAC in torque mode on the task distribution: a new sampled path every episode (circles, blended
# circles, polylines, words; 5-20 s; tool angle within +-0.5 rad), the reward's four terms
# (position, orientation, effort, smoothness), and the previous action and the pose error's
# integral in the observation (37 entries).
# The position scale is 0.02 m (the reward's default 0.05 m): 1 - tanh(e / 0.02) is 2.5x steeper
# at millimetre errors, and the orientation scale is that over the tool length (0.02 / 0.16 =
# 0.125 rad). The integral lets the policy remove a steady offset (a gravity or friction torque
# it has not learned exactly) as an integral controller would. With both, the shipped seeds'
# validation error at 20k steps was 0.92-1.45 mm, against 3.8-7.0 mm for the seeds of the config
# without them (policies/sac_torque/seeds/*/eval.csv; git show c895318:policies/sac_torque/seeds/
# seed_0/eval.csv for the earlier ones).
# Evaluations walk 6 validation paths (never training paths, never the test set).
# puma-train configs/sac_torque.yaml --seeds 0 1 2
algorithm: sac
env:
  trajectory: random
  frame_skip: 10
  action_mode: torque
  observe_previous_action: true
  observe_error_integral: true
  reward_weights: {position: 1.0, position_scale: 0.02, orientation: 1.0, orientation_scale: 0.125,
                   effort: 0.001, smoothness: 1.0}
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
eval_freq: 5000
n_eval_episodes: 6
checkpoint_freq: 25000
save_replay_buffer: true
out_dir: runs/sac_torque
device: cpu
progress_bar: false
max_minutes: 29  # the budget per seed (at most 30) on the 2-core machine; total_steps may end a run first
