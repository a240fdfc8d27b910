"""Progress of ``puma-eval``'s long stages on stderr: the batches, the figures, the video.

One bar at a time (tqdm's, when it is installed: the ``rl`` extra), each with a label and a total,
cleared when the next stage starts, so stdout keeps only the summary. Off with ``--no-progress``
and whenever stderr is not a terminal (a log file or a pipe gets no bar characters). Without tqdm,
one line per stage.
"""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Callable
from typing import Any, TextIO


class Progress:
    """``task(label, total)`` starts a stage; ``set(k)`` or ``update(n)`` moves it on."""

    def __init__(self, enabled: bool = True, stream: TextIO | None = None) -> None:
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(enabled and isatty is not None and isatty())
        self._tqdm = importlib.util.find_spec("tqdm") is not None
        self._bar: Any = None
        self._done = 0
        self._watch: Callable[[], None] | None = None

    def watch(self, check: Callable[[], None] | None) -> None:
        """``check()`` at every step of a stage from now on (None: no longer): it may raise, e.g.
        ``play_jobs`` raising a second process's error while this one plays a batch."""
        self._watch = check

    def task(self, label: str, total: int | None = None, unit: str = "step") -> None:
        """Start the stage ``label`` of ``total`` units (None: set later by ``set_total``)."""
        self._close_bar()
        self._done = 0
        if not self.enabled:
            return
        if self._tqdm:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=label, unit=unit, file=self.stream, leave=False, mininterval=0.2)
        else:
            print(f"{label} ...", file=self.stream, flush=True)

    def set_total(self, total: int) -> None:
        if self._bar is not None:
            self._bar.total = total
            self._bar.refresh()

    def set(self, done: int) -> None:
        """The stage has ``done`` units behind it."""
        self.update(done - self._done)

    def update(self, n: int = 1) -> None:
        if self._watch is not None:
            self._watch()
        self._done += n
        if self._bar is not None and n:
            self._bar.update(n)

    def _close_bar(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def close(self) -> None:
        self._close_bar()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
