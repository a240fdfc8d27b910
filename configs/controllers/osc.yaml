# Inertia-decoupled operational space control on the seed's Table 3 numbers (tuned there for the
# Jacobian-transpose law of C2; here read as accelerations): the law the C3 plots are drawn with.
type: osc
kp: [2500.0, 1500.0, 400.0]    # [1/s^2] per task axis (x, y, alpha)
kv: [20.0, 100.0, 40.0]        # [1/s]
friction_compensation: false
singularity_damping: 1.0e-4    # [1/kg] eigenvalue threshold of J M^-1 J^T (exact inverse above, damped below)
friction_smoothing: 0.01       # [rad/s] tanh(dq / eps) for the Coulomb term (unused here)
