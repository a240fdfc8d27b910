"""Benchmarks of ``PumaTrack-v0``: physics ceiling, env step against Gymnasium's Reacher-v5, closed-loop
baselines, vector envs, SAC training and memory, measured side by side in one run.

Run ``python -m benchmarks`` (full, several minutes) or ``python -m benchmarks --quick`` (about a
minute, a smoke run; the test suite runs smaller sizes still, in its own process). Every rate is
the median over repeated timed blocks after a warm-up; ratios are taken within one run (the medians
of per-round ratios of interleaved blocks), because the absolute numbers move with the load of the
machine. Results go to a table on stdout and to JSON (``benchmarks/results.json`` by default,
``results-quick.json`` for the quick mode). A section's module runs its sections alone, with the
same options: ``python -m benchmarks.vector`` is ``python -m benchmarks --only vector`` (``physics``:
``ceiling`` and ``env_step``; ``evaluation``: ``eval``).
"""
