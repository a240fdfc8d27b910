"""The output folder a run takes: one run at a time (``RunLock``), and what a run refuses of it
before it trains (``check_out_dir``: a file in its place, another run's lock, a run it would
overwrite), which ``--check`` and ``--seeds`` check up front, writing nothing.

A run holds an exclusive ``fcntl.flock`` on ``DIR/.lock`` (``RunLock``), so a second run on the
same folder is refused instead of writing the same files; the lock goes with the process, so a
crashed run leaves none behind.
"""

from __future__ import annotations

import errno
import os
import sys

from train.training.artifacts import RunPaths, before_first_checkpoint, latest_checkpoint


def make_run_folder(paths: RunPaths, create: bool = True) -> None:
    """Create the run folder (and its parents); a ``ValueError`` naming it when it cannot be one.
    With ``create=False`` nothing is made: only a file where the folder or a parent of it would be
    is named, as the creation would name it."""
    try:
        if create:
            paths.root.mkdir(parents=True, exist_ok=True)
            return
        there = next(p for p in (paths.root, *paths.root.parents) if p.exists())  # the first that exists
        if there == paths.root and not there.is_dir():
            raise FileExistsError
        if not there.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR))
    except FileExistsError:
        raise ValueError(f"out_dir {str(paths.root)!r} is a file, not a folder; pass --out DIR for a folder") from None
    except OSError as error:
        raise ValueError(f"out_dir {str(paths.root)!r}: cannot create the folder ({error.strerror or error})") from None


def _lock(paths: RunPaths, create: bool) -> int | None:
    """An open descriptor of ``paths.lock`` holding its ``flock`` (None: no lock file to take, or
    no ``flock`` on this platform); a ``ValueError`` naming the folder when another process holds it."""
    if sys.platform == "win32":
        return None
    import fcntl

    try:
        fd = os.open(paths.lock, os.O_RDWR | (os.O_CREAT if create else 0), 0o644)
    except (FileNotFoundError, NotADirectoryError):  # no folder (yet), or a file in its place
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "unknown"
        os.close(fd)
        raise ValueError(
            f"out_dir {str(paths.root)!r} is in use by another puma-train run (pid {holder}); "
            "wait for it to end or pass --out DIR for a new run"
        ) from None
    except BaseException:
        os.close(fd)
        raise
    return fd


class RunLock:
    """Exclusive use of a run folder while this object holds it: an ``flock`` on ``DIR/.lock``,
    which names this process's pid for the error of the run it keeps out. The lock file stays
    (deleting it would let a run waiting on the old file and one on a new file both in)."""

    def __init__(self, paths: RunPaths) -> None:
        make_run_folder(paths)
        self._fd = _lock(paths, create=True)
        if self._fd is not None:
            os.ftruncate(self._fd, 0)
            os.write(self._fd, f"{os.getpid()}\n".encode("ascii"))

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor drops its flock
            self._fd = None


def check_unlocked(paths: RunPaths) -> None:
    """Raise ``RunLock``'s ``ValueError`` when another process holds the folder's lock (creates nothing)."""
    fd = _lock(paths, create=False)
    if fd is not None:
        os.close(fd)


def check_no_run(paths: RunPaths) -> None:
    """``ValueError`` when the folder already holds a run (``model.zip``, ``eval.csv`` or a
    checkpoint), which a new run there would overwrite; saying how to continue it or start again."""
    checkpoint = latest_checkpoint(paths)
    existing = [p.name for p in (paths.model, paths.eval_csv) if p.exists()]
    if checkpoint is not None:
        existing.append(f"checkpoints/{checkpoint.model.name}")
    if existing:
        held = f"out_dir {str(paths.root)!r} already holds a run ({', '.join(existing)})"
        if checkpoint is None:  # only model.zip or eval.csv: nothing to continue
            raise ValueError(f"{held}: {before_first_checkpoint(paths)}")
        raise ValueError(f"{held}; pass --resume to continue it or --out DIR for a new one")


def check_out_dir(paths: RunPaths, resume: bool) -> None:
    """What a run refuses of its output folder before it trains, checked without writing anything:
    a file in its place (``make_run_folder``), another run's lock and, unless it continues the run
    there (``resume``), a run it holds (``check_no_run``)."""
    make_run_folder(paths, create=False)
    check_unlocked(paths)
    if not resume:
        check_no_run(paths)
