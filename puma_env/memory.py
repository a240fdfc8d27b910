"""The memory this machine has (in all, and available), and sizes in bytes as the messages that refuse a run too
large for it give them (the vector env's ``num_envs``, puma-eval's episode logs, puma-train's buffers)."""

from __future__ import annotations

import os


def physical_memory() -> int | None:
    """This machine's memory [bytes], or None where the system does not say."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None


def available_memory() -> int | None:
    """Bytes the system can give a new process without swapping (``MemAvailable`` of
    ``/proc/meminfo``); None where that is not known (not Linux)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def size_text(count: float) -> str:
    """Bytes in binary units, as NumPy's allocation errors give them: "2.26 TiB"."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if count < 1024 or unit == "TiB":
            return f"{count:.3g} {unit}" if unit != "B" else f"{int(count)} B"
        count /= 1024
    raise AssertionError("unreachable")
