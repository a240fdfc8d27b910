geometry:
  a2: 0.4317871192082548
  a3: -0.020289654440241812
  d4: 0.43312082949933695
  l3: 0.15997912883819118
joints:
  motor_inertia:
  - 4.71
  - 0.83
  - 0.179
  placement: link
  viscous:
  - 20.629502056326064
  - 11.212898364400841
  - 0.8978236319530478
  coulomb:
  - 8.206571357643377
  - 2.1742125123618803
  - 0.23798761271442573
  extra_inertia:
  - 0.5833816750222637
  - 0.0
  - 0.0
identified_from: benchmarks/pumasim/pumasim_step_log.tsv
kept_from_nominal: the links' masses, centres of mass and inertias, and the motor
  inertias (puma560.prm)
report:
- 'log: benchmarks/pumasim/pumasim_step_log.tsv'
- '  6201 rows every 2.0142 ms, the step at t = 496.9102 s'
- 'geometry (tip columns, every row) [m]:'
- '  a2 = 0.43179 ± 3e-08, a3 = -0.02029 ± 3e-08, d4 = 0.43312 ± 3e-08, l3 = 0.15998
  ± 3e-08'
- '  residual RMS 1.8e-07 m, worst 3.9e-06 m'
- 'the log''s law, tau = kp (q_d - q) - kv dq + G(q):'
- '  kp 400.00 / 400.00 / 400.01 Nm/rad, kv 40.00 / 40.00 / 40.00 Nm s/rad'
- '  residual RMS 0.0005 / 0.0003 / 0.0001 Nm'
- 'motor inertia: on the links (fit residual 0.233 Nm; armature: 1.776 Nm)'
- 'joints (equation error on the first 0.25 s after the step):'
- '  joint 1: viscous 20.630 ± 0.342 Nm s/rad, Coulomb 8.207 ± 0.221 Nm'
- '           extra inertia 0.583 ± 0.028 kg m^2; residual RMS 0.277 Nm'
- '  joint 2: viscous 11.213 ± 0.183 Nm s/rad, Coulomb 2.174 ± 0.095 Nm'
- '           residual RMS 0.189 Nm'
- '  joint 3: viscous 0.898 ± 0.070 Nm s/rad, Coulomb 0.238 ± 0.064 Nm'
- '           residual RMS 0.241 Nm'
- 'replay of the log''s law on the identified plant, RMS q error per joint [mrad]:'
- '  fitted 0-0.25 s 0.33 / 0.35 / 0.22'
- '  held back 0.25-0.8 s 0.43 / 0.65 / 0.10'
- 'kept from the nominal model (the log does not determine them):'
- '  the links'' masses, centres of mass and inertias, and the motor inertias (puma560.prm)'
- '  and no extra inertia on joint 2, joint 3 (its fit is below 3 standard errors)'
