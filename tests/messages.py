"""``exactly(message)``: the ``match=`` pattern of the whole message, start to end."""

from __future__ import annotations

import re


def exactly(message: str) -> str:
    """A ``pytest.raises(..., match=...)`` pattern that only the whole ``message`` matches."""
    return f"^{re.escape(message)}$"
