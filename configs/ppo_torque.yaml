# PPO in torque mode on the task distribution of configs/sac_torque.yaml (the same paths: circles up
# to 0.3 m/s and 0.25 m radius among the sampled paths, the same reward, the previous action and
# the pose error's integral observed), on 32 native vector envs stepped as one batch, with the
# plant drawn per episode: payload 0-1.5 kg, friction 1-1.5 x nominal. Seed 0 with and without
# these ranges, trained side by side at the earlier error_observation_gain 1 (trial runs, not kept:
# docs/training.md's note on trial numbers): 1.94 mm against 117 mm on the validation paths at 200k
# env steps (the one without still ended episodes early).
# Each rollout is 64 steps of the 32 envs (2048 env steps), learned from in 10 epochs of
# minibatches of 512; the policy's initial standard deviation is exp(-2) = 0.14 of the action
# range; gamma 0.98 and lambda 0.95; no observation normalization. The pose and velocity errors are
# observed 3 x finer than the env's default (error_observation_gain 3: read up to their clip at
# 33 mm and 0.33 m/s): seed 0 with g = 3 and 10, side by side for 14 minutes, ended at validation
# RMS 0.043 and 0.052 mm, where g = 1 had ended at 0.068 in its 14 (each run's eval.csv); with
# g = 10 the velocity error clips at 0.1 m/s, below C1's jump to 0.25 m/s at its start, and its C1
# max error was 4.47 mm against 3.67 with g = 3 (the docs' Training page: what helped PPO).
# A seed's budget is max_minutes of wall time: total_steps is more than a seed reached in that time
# on the shared 2-core machine (the shipped seeds' eval.csv), so the learning rate decays linearly
# over the budget but not to 0.
# The sweep of the settings that matter is python -m train.studies.ppo_sweep (docs: Training).
# puma-train configs/ppo_torque.yaml --seeds 0 1 2
algorithm: ppo
env:
  trajectory: {distribution: {speed: [0.05, 0.3], radius: [0.05, 0.25]}}
  frame_skip: 10
  action_mode: torque
  observe_previous_action: true
  observe_error_integral: true
  error_observation_gain: 3.0
  reward_weights: {position: 1.0, position_scale: 0.005, orientation: 1.0, orientation_scale: 0.03125,
                   effort: 0.001, smoothness: 1.0}
  reset_noise_scale: 0.001
  max_position_error: 0.3
  payload_range: [0.0, 1.5]
  friction_scale_range: [1.0, 1.5]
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
  policy_kwargs: {net_arch: [256, 256], activation: relu}
normalize: {observation: false, reward: false}
total_steps: 1600000
seed: 0
n_envs: 32
vec_env: native
eval_freq: 50000
n_eval_episodes: 6
checkpoint_freq: 200000
out_dir: runs/ppo_torque
device: cpu
progress_bar: false
max_minutes: 14  # the budget per seed (at most 15 with start and the last save)
