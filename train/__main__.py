"""``python -m train``: the ``puma-train`` CLI."""

from train.training.launch import main

raise SystemExit(main())
