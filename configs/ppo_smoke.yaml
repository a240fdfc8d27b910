# A few-second PPO run for tests: a fifth of the lab's circle (1 s = 100 steps per episode), tiny
# nets, 4 native vector envs with rollouts of 16 steps (64 env steps each), normalized observations
# and rewards.
algorithm: ppo
env:
  trajectory: {type: circle, turns: 0.2}
ppo:
  n_steps: 16
  batch_size: 32
  n_epochs: 2
  gamma: 0.98
  log_std_init: -2.0
  policy_kwargs: {net_arch: [16, 16]}
normalize: {observation: true, reward: true}
total_steps: 128
seed: 0
n_envs: 4
eval_freq: 64
n_eval_episodes: 1
checkpoint_freq: 64
out_dir: runs/ppo_smoke
progress_bar: false
