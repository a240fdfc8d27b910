"""``python -m train``: the ``puma-train`` CLI."""

from train.launch import puma_train

raise SystemExit(puma_train())
