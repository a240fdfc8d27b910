"""Signal handlers set for a block of code: ``with handling({signal.SIGTERM: handler}): ...``;
``HeldStops``: Ctrl-C and SIGTERM held between two points of a run and raised at the second.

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


class HeldStops:
    """Ctrl-C (SIGINT) and SIGTERM held from ``hold()`` to ``release()``, which restores the handlers
    before and raises ``KeyboardInterrupt`` if a stop came meanwhile (in the main thread only)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self._previous: dict[int, Any] | None = None
        self.pending = False

    def hold(self) -> None:
        if self._previous is None and threading.current_thread() is threading.main_thread():
            self._previous = {number: signal.signal(number, self._note) for number in self.SIGNALS}

    def _note(self, signum: int, frame: Any) -> None:
        self.pending = True

    def restore(self) -> bool:
        """The handlers before ``hold()`` back; whether a stop came meanwhile (it is then forgotten)."""
        if self._previous is not None:
            for number, handler in self._previous.items():
                signal.signal(number, signal.SIG_DFL if handler is None else handler)
            self._previous = None
        pending, self.pending = self.pending, False
        return pending

    def release(self) -> None:
        """``restore()``, then ``KeyboardInterrupt`` if a stop came while held."""
        if self.restore():
            raise KeyboardInterrupt("a stop held until the update ended")
