"""A pytest plugin that says where the suite's CPU time goes:
``PYTHONPATH=tests python -m pytest -n 0 -p cpu_report [--cpu-report-top 30]``.

Per test (setup, call and teardown together): the CPU seconds of this process and of the child
processes it waited for (a ``subprocess.run``, a forked evaluation worker, ``--seeds`` runs), and
the wall seconds. The terminal summary lists the costliest tests, the totals per file and the whole
suite's CPU. Run it in one process (``-n 0``): what the suite costs, not how two workers share it.
The README's ``pytest`` takes at least this total over what the machine's cores do at once
(``python -m benchmarks.cores``), plus each worker's collection.
"""

from __future__ import annotations

import resource
import time
from collections import Counter
from dataclasses import dataclass
from typing import Any

import pytest


@dataclass(frozen=True)
class TestCost:
    nodeid: str
    own_s: float  # CPU of this process (user + system) [s]
    children_s: float  # CPU of the child processes waited for during the test [s]
    wall_s: float

    @property
    def cpu_s(self) -> float:
        return self.own_s + self.children_s


_COSTS: list[TestCost] = []


def _cpu() -> tuple[float, float]:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime, children.ru_utime + children.ru_stime


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--cpu-report-top", type=int, default=30, help="cpu_report: tests listed (default 30)")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: Any) -> Any:
    own, children = _cpu()
    start = time.perf_counter()
    yield
    own_after, children_after = _cpu()
    _COSTS.append(TestCost(item.nodeid, own_after - own, children_after - children, time.perf_counter() - start))


def pytest_terminal_summary(terminalreporter: Any, config: pytest.Config) -> None:
    if not _COSTS:
        return
    write = terminalreporter.write_line
    top = config.getoption("--cpu-report-top")
    write("")
    write(f"CPU per test [s], the {top} costliest (own process + waited children; wall):")
    for cost in sorted(_COSTS, key=lambda c: -c.cpu_s)[:top]:
        parts = f"{cost.own_s:5.2f} + {cost.children_s:5.2f}; wall {cost.wall_s:5.2f}"
        write(f"  {cost.cpu_s:6.2f} ({parts})  {cost.nodeid}")
    per_file: Counter[str] = Counter()
    for cost in _COSTS:
        per_file[cost.nodeid.split("::", 1)[0]] += cost.cpu_s
    write("CPU per file [s]:")
    for name, seconds in per_file.most_common(15):
        write(f"  {seconds:6.1f}  {name}")
    own, children = sum(c.own_s for c in _COSTS), sum(c.children_s for c in _COSTS)
    write(f"CPU of {len(_COSTS)} tests: {own + children:.1f} s ({own:.1f} in this process, {children:.1f} in children)")
