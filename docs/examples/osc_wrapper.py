from controllers import make_controller


class MyController:  # a start for your own law: it hands every call on to OSC
    def __init__(self):
        self.osc = make_controller("osc")

    def reset(self, trajectories, env_ids=None):  # the N envs' task-space paths, at the start
        self.osc.reset(trajectories, env_ids)  # each: duration, space, sample(t) -> (x, dx, ddx)

    def __call__(self, t, q, dq):  # t (N,) [s], q and dq (N, 3) [rad, rad/s]
        return self.osc(t, q, dq)  # (N, 3) joint torques [Nm]; the env clips them
