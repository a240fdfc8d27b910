puma-eval --out docs/results > docs/results/summary.txt
puma-eval --scenarios pumasim --no-figures --out docs/results/pumasim > docs/results/pumasim/summary.txt
puma-eval --scenarios pumasim_tracker --no-figures --out docs/results/pumasim_tracker > docs/results/pumasim_tracker/summary.txt
puma-identify benchmarks/pumasim/pumasim_step_log.tsv --out docs/results/identified/model.yaml > docs/results/identified/identify.txt
puma-eval --controllers osc_observer@docs/results/identified/model.yaml osc@docs/results/identified/model.yaml --scenarios pumasim --no-figures --out docs/results/identified > docs/results/identified/summary.txt
puma-eval --controllers mpc,osc,osc_observer,sac_torque,sac_residual,ppo_torque --no-figures --out docs/results/mpc > docs/results/mpc/summary.txt
python -m train.studies.seed_report --out docs/results/seeds
python -m train.studies.tracker_report --out docs/results/tracker
python -m train.studies.results_table docs/results/scorecard.json
python -m train.studies.results_table docs/results/mpc/scorecard.json
python -m benchmarks.mpc_call
