# B2: joint PD + gravity compensation along a cubic spline (task paths: IK knots + Hermite cubics).
type: spline_pd
kp: [6000.0, 3000.0, 500.0]    # [Nm/rad]
kv: [300.0, 110.0, 16.0]       # [Nm s/rad]
knot_spacing: 0.1              # [s] largest time between inverse-kinematics knots
elbow: down                    # the lab's inverse-kinematics branch
