# A few-second run for tests: a fifth of the lab's circle (1 s = 100 steps per episode), tiny nets.
env:
  trajectory: {type: circle, turns: 0.2}
sac:
  buffer_size: 1000
  learning_starts: 100
  batch_size: 32
  gamma: 0.98
  policy_kwargs: {net_arch: [16, 16]}
total_steps: 300
seed: 0
eval_freq: 150
n_eval_episodes: 1
checkpoint_freq: 150
save_replay_buffer: true
out_dir: runs/sac_smoke
progress_bar: false
