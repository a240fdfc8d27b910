# Residual SAC on the task distribution: torque = the momentum-observer OSC (osc_observer: the
# seed's gains, the MJCF's nominal friction, a disturbance observer of bandwidth 100 1/s) + action x
# 10 % of the limits. The observer does not see the residual: it estimates it with every other
# torque its model lacks and cancels its slow part, so the residual acts above the observer's
# bandwidth and a biased policy cannot drag the arm off the path. The actor's mean starts at zero,
# so the policy starts as that controller and training only has to improve on it. A payload of
# 0-2 kg is drawn per episode, a new sampled path every episode. The observation adds the previous
# action and the pose error's integral.
# Evaluations walk 6 validation paths (never the test set).
# The reward scales are ten times finer than the reward's defaults (0.005 m, and 0.005 m / L3 =
# 0.03125 rad), so the residual gets a gradient at sub-millimetre errors. The smoothness weight is per
# residual action (a change of 1 is 10 % of the limits, so a torque change costs 100 x as much in
# residual units): 0.1 here weighs a change of torque 10 x as much as a torque policy's default weight
# 1 does (python -m train.studies.reward_terms measures each term per step for a controller).
# puma-train configs/sac_residual.yaml --seeds 0 1 2
algorithm: sac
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
  policy_kwargs: {net_arch: [256, 256], activation: relu, zero_initial_mean: true}
total_steps: 100000
seed: 0
n_envs: 1
vec_env: dummy
eval_freq: 5000
n_eval_episodes: 6
checkpoint_freq: 25000
save_replay_buffer: true
out_dir: runs/sac_residual
device: cpu
progress_bar: false
max_minutes: 29  # the budget per seed (at most 30) on the 2-core machine; total_steps may end a run first
