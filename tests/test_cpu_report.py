"""The suite's CPU report (``-p cpu_report``): each test's own and children's CPU, the totals."""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

TESTS = Path(__file__).resolve().parent


def test_the_report_counts_a_tests_own_cpu_and_its_childrens(pytester, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(TESTS))  # where the plugin is, as the documented command sets it
    pytester.makepyfile(
        test_work=textwrap.dedent(
            """
            import subprocess, sys

            def test_spins():
                total = 0
                for i in range(3_000_000):
                    total += i

            def test_spawns():
                subprocess.run([sys.executable, "-c", "sum(range(3_000_000))"], check=True)
            """
        )
    )
    result = pytester.runpytest_subprocess("-p", "cpu_report", "-p", "no:xdist", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=2)
    out = result.stdout.str()
    assert "CPU of 2 tests: " in out and "test_work.py" in out
    row = re.compile(r"^\s*([\d.]+) \(\s*([\d.]+) \+\s*([\d.]+); wall\s*[\d.]+\)\s+(\S+)$")
    rows = {m[4]: (float(m[1]), float(m[2]), float(m[3])) for line in out.splitlines() if (m := row.match(line))}
    (cpu, own, children), spawns = rows["test_work.py::test_spins"], rows["test_work.py::test_spawns"]
    assert own > 0.02 and children == 0.0 and cpu == own  # a loop of this process
    assert spawns[2] > 0.02  # the child interpreter's start and loop
