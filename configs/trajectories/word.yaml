# C5: "PUMA" in block capitals, 0.1 m high, one polyline stopping at every corner, 16.9 s.
# Same as preset("word").
type: word
text: PUMA
origin: [0.42, 0.28]       # m, lower left corner of the first letter
height: 0.1                # m
width: 0.07                # m
spacing: 0.025             # m between letters
orientation: 0.0           # rad
max_speed: 0.2             # m/s
max_accel: 0.5             # m/s^2
