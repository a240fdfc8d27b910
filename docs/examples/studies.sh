python -m train.studies.seed_report --curves docs/sac_seeds.png
python -m train.studies.time_to_target runs/compare/sac runs/compare/crossq runs/compare/tqc --target-mm 10
python -m train.studies.reward_terms
python -m train.studies.observation_scales
python -m train.path_sets configs/paths/test.yaml --seed 900001 --count 24
python -m benchmarks.observer_variants
