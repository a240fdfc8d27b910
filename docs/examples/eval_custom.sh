puma-eval --trajectory configs/trajectories/word.yaml --trajectory square --payload 0.5
puma-eval --controllers osc --scenarios nominal --friction-scale 2 --torque-noise 0.01
puma-eval --controllers osc --scenarios circle --video c1.gif
