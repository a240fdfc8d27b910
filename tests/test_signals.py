"""train.training.signals: ``handling``'s handlers hold for the block, in the main thread only; ``HeldStops``
holds Ctrl-C and SIGTERM and raises a held stop once."""

from __future__ import annotations

import os
import signal
import threading

import pytest

from train.training.signals import HeldStops, handling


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


def test_held_stops_restore_the_handlers_after_two_holds_and_raise_a_stop_once():
    before = {number: signal.getsignal(number) for number in HeldStops.SIGNALS}
    stops = HeldStops()
    stops.hold()
    stops.hold()  # a second hold keeps the handlers of before the first
    os.kill(os.getpid(), signal.SIGTERM)  # held: noted, not raised
    assert stops.pending
    with pytest.raises(KeyboardInterrupt):
        stops.release()
    assert {number: signal.getsignal(number) for number in HeldStops.SIGNALS} == before
    try:
        stops.release()  # the stop was raised once: nothing more
    except KeyboardInterrupt:
        pytest.fail("the held stop was raised a second time")
    stops.hold()
    assert stops.restore() is False  # nothing came while held
