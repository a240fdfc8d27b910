import numpy as np

from controllers import make_controller, torques_to_action
from puma_env.trajectories import preset
from puma_env.vector import PumaTrackVectorEnv

paths = [preset("circle"), preset("square"), preset("line"), preset("circle")]
envs = PumaTrackVectorEnv(num_envs=4, trajectory=paths, autoreset_mode="disabled")
ctrl = make_controller("osc")
obs, info = envs.reset(seed=0)
ctrl.reset(paths)  # one trajectory per env
ended = np.zeros(4, dtype=bool)
while not ended.all():  # an ended env is frozen (autoreset disabled) until a reset names it
    tau = ctrl(info["time"], info["q"], info["dq"])  # (4,) times, (4, 3) states -> (4, 3) torques
    obs, reward, terminated, truncated, info = envs.step(torques_to_action(tau, envs.torque_limits))
    ended |= terminated | truncated
print(np.round(1000 * info["position_error"], 3), "mm at each path's end")
