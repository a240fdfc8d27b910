puma-eval --out docs/results > docs/results/summary.txt
puma-eval --scenarios pumasim --no-figures --out docs/results/pumasim > docs/results/pumasim/summary.txt
python -m train.studies.seed_report --out docs/results/seeds
python -m train.studies.results_table docs/results/scorecard.json
