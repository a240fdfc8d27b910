import gymnasium as gym

import puma_env  # noqa: F401
from controllers import make_controller, torques_to_action

env = gym.make("PumaTrack-v0", trajectory="circle")  # C1: one circle in 5 s
ctrl = make_controller("osc")  # the seed's gains, from configs/controllers/osc.yaml
obs, info = env.reset(seed=0)
ctrl.reset(env.unwrapped.trajectory)
terminated = truncated = False
while not (terminated or truncated):
    tau = ctrl(info["time"], info["q"], info["dq"])  # joint torques [Nm]
    obs, reward, terminated, truncated, info = env.step(torques_to_action(tau, env.unwrapped.torque_limits))
print(f"t = {info['time']:.2f} s, last position error {1000 * info['position_error']:.3f} mm")
