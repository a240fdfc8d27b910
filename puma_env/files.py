"""Writing a file atomically: a reader (or a run that is killed) sees the old file or the complete
new one, never a half-written one. The scorecards, figures, videos, models, checkpoints, configs,
reports and benchmark results are written through it (appended logs and the run lock are not).
Whether a path given on a command line can be written (``file_path_problem``,
``folder_path_problem``) is asked before the work that writes it, not after."""

from __future__ import annotations

import os
import secrets
import tempfile
from collections.abc import Callable
from pathlib import Path


def atomic_write(path: str | os.PathLike[str], write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp)`` for a temporary file next to ``path`` (its folder made when missing),
    flush it to disk, then move it over ``path`` with ``os.replace``; on any error the temporary
    file is removed and ``path`` is as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # A fresh name (not mkstemp: its 0600 mode would stick to the final file); the real suffix
    # last, since SB3 and matplotlib pick the format from it.
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.{secrets.token_hex(4)}.tmp{path.suffix}")
    try:
        write(tmp)
        with tmp.open("rb") as stream:
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_bytes(data))


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_error(folder: Path) -> str | None:
    """Why no file can be written into the existing ``folder`` (a temporary one is tried), or None."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            return None
    except OSError as error:
        return str(error.strerror or error)


def _place_problem(option: str, path: Path, places: tuple[Path, ...]) -> str | None:
    """Why ``OPTION PATH`` cannot be written below the first of ``places`` that exists, or None."""
    place = next((p for p in places if p.exists()), None)
    if place is None:
        return None
    if not place.is_dir():
        return f"{option} {path}: {place} is a file, not a folder"
    reason = write_error(place)
    return None if reason is None else f"{option} {path}: cannot write into {place} ({reason})"


def name_problem(option: str, text: str, what: str = "file") -> str | None:
    """Why ``OPTION TEXT`` names no path, or None: an empty or blank name, which ``Path`` would read
    as the current folder."""
    return None if text.strip() else f"{option} must be a non-empty {what} name, got {text!r}"


def file_path_problem(option: str, path: str | Path) -> str | None:
    """Why ``OPTION PATH`` could not be written as a file, or None: a name as given (a ``str``) that
    is empty (``name_problem``), a folder, a path below a file, or one whose nearest existing folder
    takes no file."""
    if isinstance(path, str):
        if (problem := name_problem(option, path)) is not None:
            return problem
        path = Path(path)
    if path.is_dir():
        return f"{option} {path} is a folder; give a file path"
    return _place_problem(option, path, tuple(path.parents))


def folder_path_problem(option: str, path: Path) -> str | None:
    """Why ``OPTION PATH`` could not be a folder to write into, or None: it or a parent is a file,
    or the nearest existing one of them takes no file."""
    return _place_problem(option, path, (path, *path.parents))
