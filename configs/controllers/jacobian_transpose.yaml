# The sheet's C2 law tau = J^T (kp e + kv de) + G(q), with the seed's Table 3 numbers as gains.
type: jacobian_transpose
kp: [2500.0, 1500.0, 400.0]    # [N/m, N/m, Nm/rad]
kv: [20.0, 100.0, 40.0]        # [N s/m, N s/m, Nm s/rad]
