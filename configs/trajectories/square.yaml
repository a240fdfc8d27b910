# C5: the axis-aligned square inscribed in the lab's circle (side 0.283 m), counter-clockwise from
# its lower right corner, stopping at each corner, 10.6 s. Same as preset("square").
type: polygon
center: [0.6, 0.35]        # m
radius: 0.2                # m, circumradius
sides: 4
start_angle: -0.7853981633974483   # rad = -pi/4
orientation: 0.0           # rad
max_speed: 0.2             # m/s
max_accel: 0.5             # m/s^2
