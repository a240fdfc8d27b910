puma-eval                                                # every controller, the default scenarios, the figures
puma-eval --no-figures                                   # the same scorecard, no figures
puma-eval --controllers osc --scenarios nominal          # one controller on C4
puma-eval --controllers osc spline_pd --scenarios circle payload --seeds 0 1 2
puma-eval --scenarios all --out runs/everything          # every scenario, into a folder of your choice
puma-eval --controllers osc --scenarios nominal --json   # stdout: the scorecard as JSON only (the run folder is written as always)
