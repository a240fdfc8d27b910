import numpy as np

from puma_env import load_model
from puma_env.trajectories import check_feasible, preset, word_path
from puma_env.trajectories.sampler import sample_path

c4 = preset("blended_circles")
p, dp, ddp = c4.sample(2.5)  # (x, y, alpha) [m, m, rad] and its two derivatives at t = 2.5 s
print(c4.duration, p, dp, ddp)
report = check_feasible(word_path("Hi!", height=0.08), load_model())  # reach, conditioning, joint ranges, torques
print(report.summary())
path, config = sample_path(np.random.default_rng(0))  # one draw of the env's task distribution
print(config["type"], path.duration)
