puma-train configs/sac_torque.yaml                                     # one run, into runs/sac_torque
puma-train configs/sac_torque.yaml --set sac.learning_rate=1e-4 --out runs/lr    # any key, from the command line
puma-train configs/sac_torque.yaml --out runs/lr --set total_steps=600000 --resume   # continue a run, further
puma-train configs/sac_residual.yaml --seeds 0 1 2 --jobs 2                # three seeds, two at a time
puma-train configs/sac_torque.yaml --set algorithm=tqc --out runs/tqc      # sb3-contrib's TQC (or crossq)
