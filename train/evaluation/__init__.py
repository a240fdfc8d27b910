"""``puma-eval``: the scorecard of controllers on PumaTrack-v0 scenarios, and the lab's figures.

The command line is ``train.evaluation.cli``; what runs is ``episodes`` (one batch per controller)
and ``batches`` (every batch of a run, on two cores), what is scored ``scenarios`` and
``scorecard``, what is drawn ``figure_runs`` and ``figures``.
"""
