# Joint-space computed torque along the path's inverse kinematics (exact, at every control instant):
# tau = M(q) (ddq_d + kv (dq_d - dq) + kp (q_d - q)) + C dq + G + nominal friction.
type: computed_torque
kp: [1600.0, 1600.0, 1600.0]   # [1/s^2] per joint: natural frequency 40 rad/s
kv: [80.0, 80.0, 80.0]         # [1/s] per joint: damping ratio 1
friction_compensation: true    # nominal viscous + Coulomb of the controllers' model
friction_smoothing: 0.01       # [rad/s] coulomb * tanh(dq / eps)
elbow: down                    # the lab's inverse-kinematics branch
