# The torque policy of configs/ppo_torque.yaml (the same learner, paths, reward and budget; the
# errors observed at the env's default scale, as its seeds trained) for a
# robot with an external tracker: the observation's tip pose, velocity and errors are the tracker's
# (sensors: encoders+tracker), and every episode draws its own plant dynamics from ranges wide
# enough to hold the course simulator's as puma560.prm gives them (its reflected motor inertia
# and links make M(q)'s diagonal 1.00-1.28 x the default plant's, its viscous friction 1.8-2.2 x
# and its Coulomb friction 1.8-3.3 x): payload 0-1.5 kg, friction 1-3.5 x nominal, all link and motor
# inertias 0.8-1.3 x. It is never trained on the course simulator itself (plant: default); it
# is scored there by puma-eval --scenarios pumasim pumasim_tracker. The factors above:
# python -m train.studies.plant_ratios
# puma-train configs/ppo_torque_tracker.yaml --seeds 0 1 2
algorithm: ppo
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
  payload_range: [0.0, 1.5]
  friction_scale_range: [1.0, 3.5]
  inertia_scale_range: [0.8, 1.3]
  sensors: encoders+tracker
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
out_dir: runs/ppo_torque_tracker
device: cpu
progress_bar: false
max_minutes: 14  # the budget per seed (at most 15 with start and the last save)
