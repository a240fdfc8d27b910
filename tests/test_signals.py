"""train.training.signals.handling: the handlers hold for the block, in the main thread only."""

from __future__ import annotations

import signal
import threading

from train.training.signals import handling


def _mine(signum, frame):
    raise RuntimeError("not called")


def test_the_handler_holds_for_the_block_and_the_previous_comes_back():
    before = signal.getsignal(signal.SIGUSR1)
    with handling({signal.SIGUSR1: _mine}):
        assert signal.getsignal(signal.SIGUSR1) is _mine
    assert signal.getsignal(signal.SIGUSR1) == before


def test_off_the_main_thread_the_handlers_stay_as_they_are():
    seen = []

    def block():
        with handling({signal.SIGUSR1: _mine}):  # signal.signal would raise ValueError here
            seen.append(signal.getsignal(signal.SIGUSR1))

    before = signal.getsignal(signal.SIGUSR1)
    thread = threading.Thread(target=block)
    thread.start()
    thread.join()
    assert seen == [before]
