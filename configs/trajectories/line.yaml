# C5: the circle's horizontal diameter, from (0.8, 0.35) to (0.4, 0.35) and back, stopping at
# each end (minimum-jerk segments, peak 0.2 m/s, 0.5 m/s^2), 7.5 s. Same as preset("line").
type: line
start: [0.8, 0.35]         # m
end: [0.4, 0.35]           # m
repeats: 1
orientation: 0.0           # rad
max_speed: 0.2             # m/s
max_accel: 0.5             # m/s^2
