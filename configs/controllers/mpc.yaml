# Receding-horizon tracking within the torque limits (controllers/mpc.py): a QP in the task
# acceleration over the horizon, the torque limits as hard constraints, the momentum observer's
# estimate in the prediction. The weights are relative to the acceleration term's 1.
type: mpc
horizon: 10                              # [steps] of `step`
step: 0.01                               # [s] the env's control period
position_weight: [6.0e+7, 6.0e+7, 6.0e+6]  # [1/s^4] per task axis (x, y, alpha)
velocity_weight: [1.0e+3, 1.0e+3, 1.0e+3]  # [1/s^2]
acceleration_weight: [1.0, 1.0, 1.0]     # [1] on a - ddx_d
torque_rate_weight: [1.0e-3, 1.0e-3, 1.0e-3]  # [(m/s^2)^2/Nm^2] per joint, on tau_k - tau_(k-1)
torque_margin: 0.002                     # the plan keeps |tau| <= 0.998 x the limits
solver: proxsuite                        # or osqp
tolerance: 1.0e-6                        # the solver's absolute and relative residual tolerance
max_iterations: 200                      # a solve that needs more (ProxSuite: inner iterations) falls back
warm_start: true                         # from the last plan shifted by one step
# the observer OSC's settings: its model, observer, and the fallback OSC's gains
kp: [2500.0, 1500.0, 400.0]    # [1/s^2] per task axis (fallback OSC)
kv: [100.0, 100.0, 40.0]       # [1/s] (fallback OSC)
friction_compensation: true    # nominal viscous + Coulomb, in the torque map and the observer's model
singularity_damping: 1.0e-4    # [1/kg] eigenvalue threshold of J M^-1 J^T (exact inverse above, damped below)
friction_smoothing: 0.01       # [rad/s] coulomb * tanh(dq / eps)
observer_gain: 100.0           # [1/s] K_O
observer_order: 1
observer_lookahead: 0.0        # [s]
