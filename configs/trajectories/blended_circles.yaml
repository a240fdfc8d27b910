# C4: three turns of the lab's circle with parabolic blends (the env's default task), 20 s.
# beta accelerates at 2 pi/25 rad/s^2 for 5 s (0 -> pi), cruises at 2 pi/5 rad/s (pi -> 5 pi)
# and decelerates for 5 s (5 pi -> 6 pi). Same as preset("blended_circles").
type: blended_circle
center: [0.6, 0.35]        # m
radius: 0.2                # m
start_angle: 0.0           # rad
direction: 1               # counter-clockwise
orientation: 0.0           # rad
turns: 3.0
max_rate: 1.2566370614359172    # rad/s = 2 pi / 5
max_accel: 0.25132741228718347  # rad/s^2 = 2 pi / 25
