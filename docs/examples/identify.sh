puma-identify benchmarks/pumasim/pumasim_step_log.tsv --out model.yaml  # fit the course simulator's log
puma-eval --controllers osc_observer@model.yaml osc@model.yaml --scenarios pumasim  # controllers on it
