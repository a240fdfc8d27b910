pip install -e ".[zoo]"
# train (the model lands in logs/sac/PumaTrack-v0_1/PumaTrack-v0.zip)
python -m rl_zoo3.train --algo sac --env PumaTrack-v0 --gym-packages puma_env -conf configs/zoo/sac.yml
# tune on one machine: create the study once, then start workers (each a process; start several)
optuna create-study --storage sqlite:///puma.db --study-name puma --direction maximize
python -m rl_zoo3.train --algo sac --env PumaTrack-v0 --gym-packages puma_env -conf configs/zoo/sac.yml -optimize --storage sqlite:///puma.db --study-name puma --n-trials 20 -n 50000 --no-optim-plots
# score the result beside the baselines
puma-eval --policy logs/sac/PumaTrack-v0_1/PumaTrack-v0.zip
