puma-train configs/ppo_torque.yaml --seeds 0 1 2 --jobs 2                  # PPO's three seeds, two at a time
puma-train configs/ppo_torque.yaml --set normalize.observation=true --out runs/ppo_norm   # with VecNormalize
puma-eval --policy runs/ppo_torque/seed_0 --scenarios nominal payload friction circle unseen_paths
python -m train.studies.seed_report --out docs/results/seeds          # every shipped seed against its targets
python -m train.studies.time_to_target policies/sac_torque/seeds/seed_0 policies/sac_torque/seeds/seed_1 policies/sac_torque/seeds/seed_2 policies/ppo_torque/seeds/seed_0 policies/ppo_torque/seeds/seed_1 policies/ppo_torque/seeds/seed_2 --target-mm 0.5 --out docs/results/time_to_target.md
python -m train.studies.ppo_sweep --minutes 9 --jobs 2 --table docs/results/ppo_sweep.md
puma-train configs/ppo_residual.yaml --seeds 0 --out runs/ppo_residual         # the PPO residual on osc_observer
