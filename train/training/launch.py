"""``puma-train``'s entry point (the console script and ``python -m train``): it loads the command
line (``train.training.cli``, a third of a second) inside the Ctrl-C handler, so a Ctrl-C in that
moment is the run's one line too, not Python's traceback."""

from __future__ import annotations

import sys

INTERRUPTED = "puma-train: interrupted before the training began; nothing was trained"


def main() -> int:
    """``train.training.cli.main``; 130 with ``INTERRUPTED`` for a Ctrl-C while it loads."""
    try:
        from train.training.cli import main as run
    except KeyboardInterrupt:
        print(INTERRUPTED, file=sys.stderr)
        return 130
    return run()
