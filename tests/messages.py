"""``exactly(message)``: the ``match=`` pattern of the whole message, start to end;
``recorded_warnings(call)``: every warning a call emits, as plain text; ``usage_line(main, argv,
capsys)``: the one line a command's usage error ends with."""

from __future__ import annotations

import re
import warnings
from collections.abc import Callable, Sequence

import pytest

# What Gymnasium's checker says of PumaTrackEnv, all of it: the infinite observation bounds, kept on
# purpose (PumaTrackEnv's docstring says why), and no spec when the env is built directly.
GYMNASIUM_CHECKER_WARNINGS = {
    "WARN: A Box observation space minimum value is -infinity. This is probably too low.",
    "WARN: A Box observation space maximum value is infinity. This is probably too high.",
    "WARN: Not able to test alternative render modes due to the environment not having a spec. "
    "Try instantiating the environment through `gymnasium.make`",
}


def exactly(message: str) -> str:
    """A ``pytest.raises(..., match=...)`` pattern that only the whole ``message`` matches."""
    return f"^{re.escape(message)}$"


def recorded_warnings(call: Callable[[], object]) -> set[str]:
    """The messages of every warning ``call`` emits (each one, even if emitted before in this
    process), without the ANSI colour codes Gymnasium's logger adds."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        call()
    return {re.sub(r"\x1b\[[0-9;]*m", "", str(w.message)) for w in caught}


def usage_line(main: Callable[[Sequence[str]], object], argv: Sequence[str], capsys: pytest.CaptureFixture[str]) -> str:
    """The last line ``main(argv)`` prints on stderr when it exits with argparse's usage error (2)."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    return capsys.readouterr().err.strip().splitlines()[-1]
