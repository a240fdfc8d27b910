# C5: "PUMA" in the Hershey "futural" stroke font, capitals 0.1 m high, one polyline stopping at
# every vertex, 26.3 s. Same as preset("word"); any printable ASCII text works.
type: word
text: PUMA
origin: [0.38, 0.28]       # m, the first letter's box on the baseline
height: 0.1                # m, capital height
spacing: 0.0               # m, extra gap after each character (0: the font's own widths)
orientation: 0.0           # rad
max_speed: 0.2             # m/s
max_accel: 0.5             # m/s^2
