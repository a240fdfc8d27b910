"""A pytest plugin that measures what the tolerances of a run allow against what they need:
``PYTHONPATH=tests python -m pytest -n 0 -p tolerance_report tests/test_model.py ...``.

Every ``np.testing.assert_allclose`` and ``pytest.approx`` call is recorded by call site with its
tolerance and the largest error it saw (absolute, and relative where the expected value is not 0);
the terminal summary lists them. The tolerances in the tests are set from these errors with a
stated margin (at least ten times the error, or a bound the maths gives)."""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
import pytest

_RECORDS: dict[str, dict[str, Any]] = {}
_allclose, _approx = np.testing.assert_allclose, pytest.approx


def _record(site: str, tolerance: str, actual: Any, expected: Any) -> None:
    try:
        a, e = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
        error = np.nan_to_num(np.abs(a - e), nan=0.0)
        scale = np.abs(np.broadcast_to(e, error.shape))
        relative = np.divide(error, scale, out=np.zeros_like(error), where=scale > 0)
    except (TypeError, ValueError):  # not numbers: nothing to measure
        return
    entry = _RECORDS.setdefault(site, {"tolerance": tolerance, "abs": 0.0, "rel": 0.0, "calls": 0})
    entry["abs"] = max(entry["abs"], float(error.max(initial=0.0)))
    entry["rel"] = max(entry["rel"], float(relative.max(initial=0.0)))
    entry["calls"] += 1


def _caller() -> str:
    frame = sys._getframe(2)
    return f"{frame.f_code.co_filename.rsplit('/', 1)[-1]}:{frame.f_lineno}"


def _recording_allclose(actual: Any, desired: Any, rtol: float = 1e-7, atol: float = 0.0, **kwargs: Any) -> None:
    _record(_caller(), f"rtol={rtol:g} atol={atol:g}", actual, desired)
    _allclose(actual, desired, rtol=rtol, atol=atol, **kwargs)


class _RecordingApprox:
    def __init__(self, expected: Any, site: str, kwargs: dict[str, Any]) -> None:
        self.expected, self.site, self.kwargs = expected, site, kwargs
        self.inner = _approx(expected, **kwargs)

    def __eq__(self, other: object) -> bool:
        _record(self.site, " ".join(f"{k}={v:g}" for k, v in self.kwargs.items()) or "default", other, self.expected)
        return self.inner == other

    def __repr__(self) -> str:
        return repr(self.inner)


def _recording_approx(expected: Any, **kwargs: Any) -> _RecordingApprox:
    return _RecordingApprox(expected, _caller(), kwargs)


def pytest_configure(config: pytest.Config) -> None:
    np.testing.assert_allclose = _recording_allclose
    pytest.approx = _recording_approx  # type: ignore[assignment]


def pytest_terminal_summary(terminalreporter: Any) -> None:
    terminalreporter.section("tolerances: what each call site allows, and the largest error it saw")
    for site, entry in sorted(_RECORDS.items()):
        seen = f"abs {entry['abs']:.3g}  rel {entry['rel']:.3g}  ({entry['calls']} calls)"
        terminalreporter.write_line(f"{site:40s} {entry['tolerance']:26s} {seen}")
