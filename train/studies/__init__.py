"""Measurement commands behind numbers in the docs and configs (``python -m train.studies.<name>``):
``seed_report`` (learned policies over seeds), ``reward_terms`` (each reward term per step),
``time_to_target`` (wall time to a validation RMS), ``observation_scales`` (the observation peaks),
``results_table`` (the README's table from a scorecard), ``compare_scorecards`` (two runs, row by
row).
"""
