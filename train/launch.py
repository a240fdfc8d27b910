"""The command lines' entry points: ``puma-eval``, ``puma-train`` and ``puma-identify`` (their
console scripts, and ``python -m train.evaluation``, ``python -m train``, ``python -m train.identify``).
Each loads its command line (NumPy, MuJoCo, for a third of a second or more) inside a Ctrl-C
handler, so a Ctrl-C in that moment is one line and exit code 130, not Python's traceback."""

from __future__ import annotations

import importlib
import sys

TRAIN_INTERRUPTED = "puma-train: interrupted before the training began; nothing was trained"
EVAL_INTERRUPTED = "puma-eval: interrupted before the run began; nothing was run"
IDENTIFY_INTERRUPTED = "puma-identify: interrupted before the fit began; nothing was written"


def is_interrupt(error: BaseException) -> bool:
    """Whether ``error`` is a Ctrl-C: a ``KeyboardInterrupt``, or the ``ImportError`` ("initialization
    failed") an extension module such as MuJoCo's raises for one that came while it loaded, caused by it."""
    seen: set[int] = set()
    cause: BaseException | None = error
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False


def _launch(module: str, interrupted: str) -> int:
    """``module.main()``; 130 with the line ``interrupted`` for a Ctrl-C while ``module`` loads."""
    try:
        run = importlib.import_module(module).main
    except (KeyboardInterrupt, ImportError) as error:
        if not is_interrupt(error):
            raise
        print(interrupted, file=sys.stderr)
        return 130
    return run()


def puma_eval() -> int:
    """``puma-eval``: ``train.evaluation.cli.main``."""
    return _launch("train.evaluation.cli", EVAL_INTERRUPTED)


def puma_train() -> int:
    """``puma-train``: ``train.training.cli.main``."""
    return _launch("train.training.cli", TRAIN_INTERRUPTED)


def puma_identify() -> int:
    """``puma-identify``: ``train.identify.main``."""
    return _launch("train.identify", IDENTIFY_INTERRUPTED)
