"""``python -m train``: the ``puma-train`` CLI."""

from train.training.cli import main

raise SystemExit(main())
