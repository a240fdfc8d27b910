"""Signal handlers set for a block of code: ``with handling({signal.SIGTERM: handler}): ...``.

Python delivers signals to the main thread only, so off it (a run started from a thread) the
block runs with the handlers as they are. On leaving it the previous handlers come back; one not
set from Python (``signal.signal`` returns None for it) comes back as the default.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator, Mapping
from typing import Any

Handler = Callable[[int, Any], None]


@contextlib.contextmanager
def handling(handlers: Mapping[signal.Signals, Handler]) -> Iterator[None]:
    """``handlers`` (signal number -> handler) in force for the block, in the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {number: signal.signal(number, handler) for number, handler in handlers.items()}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, signal.SIG_DFL if handler is None else handler)
