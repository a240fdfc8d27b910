import gymnasium as gym

from controllers import make_controller, torques_to_action

env, ctrl = gym.make("puma_env:PumaTrack-v0", trajectory="circle"), make_controller("osc")  # C1, OSC, seed gains
obs, info = env.reset(seed=0)
ctrl.reset(env.unwrapped.trajectory)
for _ in range(500):  # 5 s at 100 Hz
    tau = ctrl(info["time"], info["q"], info["dq"])  # joint torques [Nm]
    obs, reward, terminated, truncated, info = env.step(torques_to_action(tau, env.unwrapped.torque_limits))
