puma-eval --out docs/results > docs/results/summary.txt
puma-eval --scenarios pumasim --no-figures --out docs/results/pumasim > docs/results/pumasim/summary.txt
puma-eval --controllers mpc,osc,osc_observer,sac_torque,sac_residual --no-figures --out docs/results/mpc > docs/results/mpc/summary.txt
python -m train.studies.seed_report --out docs/results/seeds
python -m train.studies.results_table docs/results/scorecard.json
python -m train.studies.results_table docs/results/mpc/scorecard.json
python -m benchmarks.mpc_call
