# SAC in torque mode on the task distribution: a new sampled path every episode (circles, blended
# circles, polylines, words; 5-20 s; tool angle within +-0.5 rad), the reward's four terms
# (position, orientation, effort, smoothness), and the previous action and the pose error's
# integral in the observation (37 entries).
# The distribution is the env's ("random") with circles up to 0.3 m/s and 0.25 m radius (the
# defaults: 0.25 m/s, 0.2 m), so that C4 (0.2 m at 0.25 m/s) lies inside it, not on its corner,
# 16 envs step together (the native vector env) and the learning rate decays linearly to 0 over
# the 480k env steps. Every seed against the targets: python -m train.studies.seed_report.
# The position scale is 0.005 m (the reward's default 0.05 m): 1 - tanh(e / 0.005) is 10x steeper at
# millimetre errors, and the orientation scale is that over the tool length (0.005 / 0.16 = 0.03125
# rad). The integral lets the policy remove a steady offset (a gravity or friction torque it has
# not learned exactly) as an integral controller would. Seed 0's validation error at 20k steps
# (each run's eval.csv): 6.97 mm with neither (default scales), 4.25 with the 0.02 m scale alone,
# 2.43 with the integral alone, 1.45 with both at 0.02 m, 0.73 at 0.01 m, 0.56 at 0.005 m (these
# scales, on the default ranges) and 0.69 at 0.0025 m (docs/training.md, Findings, has the
# commands).
# 16 envs, 480k env steps: one gradient step per vector step, so 30k gradient steps (as one env
# over 30k steps had) on 16 x the paths. Seed 0's validation error of the kept model (each run's
# eval.csv): 0.67 mm with 1 env and 30k steps, 0.52 with 4 envs and 120k, 0.35 with 8 and 240k,
# 0.30 with 16 and 480k; more gradient steps did not help (1 env, 60k steps: 0.72; 2 gradient
# steps per env step: 7.5). docs/training.md, Findings, has the commands.
# Evaluations walk 6 validation paths drawn from this distribution (never training paths, never
# the test set).
# puma-train configs/sac_torque.yaml --seeds 0 1 2
algorithm: sac
env:
  trajectory: {distribution: {speed: [0.05, 0.3], radius: [0.05, 0.25]}}
  frame_skip: 10
  action_mode: torque
  observe_previous_action: true
  observe_error_integral: true
  reward_weights: {position: 1.0, position_scale: 0.005, orientation: 1.0, orientation_scale: 0.03125,
                   effort: 0.001, smoothness: 1.0}
  reset_noise_scale: 0.001
  max_position_error: 0.3
sac:
  learning_rate: 3.0e-4
  learning_rate_schedule: linear
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  tau: 0.005
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: {net_arch: [256, 256], activation: relu}
total_steps: 480000
seed: 0
n_envs: 16
vec_env: native
eval_freq: 5000
n_eval_episodes: 6
checkpoint_freq: 25000
save_replay_buffer: true
out_dir: runs/sac_torque
device: cpu
progress_bar: false
max_minutes: 29  # the budget per seed (at most 30) on the 2-core machine; total_steps may end a run first
