"""The folder ``puma-eval`` writes a run into, checked before anything runs and left as it was
found when the run fails: ``--out DIR`` (made when missing, an existing folder written into) or a
fresh ``runs/eval-YYYYmmdd-HHMMSS``. The folders a run makes are removed again, when still empty,
by a run that fails or is interrupted; a folder that was there is never removed."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from puma_env.files import file_path_problem, name_problem, write_error
from train.evaluation.specs import UsageError


@dataclass(frozen=True)
class RunFolder:
    """The run's folder and the folders made for it (deepest first)."""

    path: Path
    made: tuple[Path, ...] = ()

    def remove_if_empty(self) -> bool:
        """Remove the folders made for the run that are still empty; True when ``path`` is gone."""
        for folder in self.made:
            try:
                folder.rmdir()
            except OSError:  # not empty (or not ours to remove): left as it is
                break
        return not self.path.exists()

    def check_writable(self, target: Path, flag: str) -> None:
        """UsageError (the run's folders removed again) unless a file ``target`` can be written
        (``puma_env.files.file_path_problem``)."""
        problem = file_path_problem(flag, target)
        if problem is not None:
            self.remove_if_empty()
            raise UsageError(problem)

    def describe(self, error: Exception) -> str:
        """One line for what stopped the run: a ``UsageError``'s message; for a write into the run's
        folder that failed (a full disk, a lost mount), where and why."""
        if not isinstance(error, OSError) or isinstance(error, UsageError):
            return str(error)
        reason = error.strerror or str(error)
        where = Path(str(error.filename)).resolve() if error.filename else None
        if where is not None and self.path.resolve() in where.parents:
            if where.name.startswith(".") and error.filename2:  # an atomic write's rename onto its file
                where = Path(str(error.filename2)).resolve()
            elif where.name.startswith("."):  # a temporary file of an atomic write: its folder is the place
                return f"cannot write into {self.path} ({reason})"
            return f"cannot write {self.path / where.relative_to(self.path.resolve())} ({reason})"
        return f"{error.filename}: {reason}" if error.filename else reason


def _missing(folder: Path) -> tuple[Path, ...]:
    """``folder`` and those of its parents that do not exist yet, deepest first."""
    return tuple(p for p in (folder, *folder.parents) if not p.exists())


def fresh_out_dir(root: Path = Path("runs")) -> Path:
    """runs/eval-YYYYmmdd-HHMMSS, with a -2, -3 ... suffix if that folder exists (never reused)."""
    stem = f"eval-{datetime.now():%Y%m%d-%H%M%S}"
    for k in range(1, 1000):
        candidate = root / (stem if k == 1 else f"{stem}-{k}")
        try:
            candidate.mkdir(parents=True, exist_ok=False)
            return candidate
        except FileExistsError:
            continue
    raise RuntimeError(f"could not create a fresh folder {root / stem}-N")


def given_path(flag: str, text: str | None, what: str) -> Path | None:
    """The path a ``flag`` names (None: not given); UsageError for an empty one, which ``Path``
    would read as the current folder."""
    if text is None:
        return None
    if (problem := name_problem(flag, text, what)) is not None:
        raise UsageError(problem)
    return Path(text)


def output_folder(out: Path | None, root: Path = Path("runs")) -> RunFolder:
    """The run's folder: ``out`` (made when missing; an existing folder is written into) or a fresh
    ``root/eval-...``; a path that names a file, or lies under one, or a folder that cannot be
    made or written into, is a ``UsageError``."""
    flag = "--out" if out is not None else "the run's folder"
    if out is not None:
        for place in (out, *out.parents):
            if place.exists() and not place.is_dir():
                where = "is a file" if place == out else f"lies under {place}, which is a file"
                raise UsageError(f"--out {out}: {where}; give a folder (it is made when missing)")
    before = _missing(root if out is None else out)
    try:
        if out is None:
            out = fresh_out_dir(root)
            before = (out, *before)
        else:
            out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        reason = error.strerror or error
        if out is None:
            raise UsageError(f"cannot make the run's folder under {root} ({reason}); give --out DIR") from None
        raise UsageError(f"--out {out}: cannot make the folder ({reason})") from None
    folder = RunFolder(out, before)
    reason = write_error(out)
    if reason is not None:
        folder.remove_if_empty()
        raise UsageError(f"{flag} {out}: cannot write into the folder ({reason})")
    return folder


def video_target(video: Path, out: Path) -> Path:
    """Where ``--video`` goes: a relative path lies in the run's folder, as every file of the run."""
    return video if video.is_absolute() else out / video
