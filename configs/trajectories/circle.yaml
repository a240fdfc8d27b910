# C1: the lab's circle, one turn in 5 s, tool upright (alpha = 0). Same as preset("circle").
# The desired velocity jumps from rest to r * omega = 0.251 m/s at t = 0, as in the lab.
type: circle
center: [0.6, 0.35]        # m, task frame (x forward, y up)
radius: 0.2                # m
start_angle: 0.0           # rad: starts at (0.8, 0.35)
angular_velocity: 1.2566370614359172   # rad/s = 2 pi / 5, counter-clockwise
orientation: 0.0           # rad
turns: 1.0
