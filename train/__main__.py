"""``python -m train``: the ``puma-train`` CLI."""

from train.cli import main

raise SystemExit(main())
