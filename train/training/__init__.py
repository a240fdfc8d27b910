"""``puma-train``: SB3 agents on PumaTrack-v0 from a YAML config.

The command line is ``train.training.cli``; the config ``config``, the engine ``sac``, its
callbacks and output files ``callbacks`` and ``artifacts``; ``seeds`` runs several seeds.
"""
