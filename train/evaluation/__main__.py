"""``python -m train.evaluation``: the ``puma-eval`` CLI."""

from train.evaluation.cli import main

raise SystemExit(main())
