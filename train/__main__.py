"""``python -m train``: the ``puma-train`` CLI."""

import sys

try:
    from train.training.cli import main
except KeyboardInterrupt:  # Ctrl-C while the CLI loads (half a second): as main says one before the training
    print("puma-train: interrupted before the training began; nothing was trained", file=sys.stderr)
    raise SystemExit(130) from None

raise SystemExit(main())
