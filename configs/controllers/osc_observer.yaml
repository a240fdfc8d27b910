# OSC with a generalized-momentum disturbance observer (De Luca & Mattone, ICRA 2005) on the
# controllers' own nominal model, the nominal friction compensated in both law and observer.
type: osc_observer
kp: [2500.0, 1500.0, 400.0]    # [1/s^2] per task axis (x, y, alpha): the seed's Table 3 numbers
kv: [100.0, 100.0, 40.0]       # [1/s] critical damping on x (the seed's 20 is 0.2 of it), seed's y, alpha
friction_compensation: true    # nominal viscous + Coulomb, in the law and in the observer's model
singularity_damping: 1.0e-4    # [1/kg] eigenvalue threshold of J M^-1 J^T (exact inverse above, damped below)
friction_smoothing: 0.01       # [rad/s] coulomb * tanh(dq / eps)
observer_gain: 100.0           # [1/s] K_O: the estimate's bandwidth
observer_order: 1              # 1: De Luca & Mattone's first-order estimate; 2: estimate and rate
observer_lookahead: 0.0        # [s] extrapolation of a second-order estimate (unused at order 1)
