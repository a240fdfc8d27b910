"""``python -m train.evaluation``: the ``puma-eval`` CLI."""

from train.launch import puma_eval

raise SystemExit(puma_eval())
