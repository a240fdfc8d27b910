puma-train sac_smoke --out runs/smoke                                # a tiny run: 300 steps on a fifth of C1
puma-eval --policy runs/smoke --controllers osc --scenarios nominal  # scored beside OSC on C4
puma-train configs/sac_torque.yaml --check                           # the shipped torque config, resolved
puma-train configs/sac_torque.yaml --seeds 0 1 2                     # its three seeds, into runs/sac_torque
puma-eval --policy runs/sac_torque/seed_0                            # one of them, beside every controller
puma-train configs/ppo_torque.yaml --seeds 0 1 2                     # PPO's, on 32 native vector envs
