"""The folder a puma-eval run writes into (``train.evaluation.run_folder``) and the memory its
size check counts on (``puma_env.memory.available_memory``, the vector env's too)."""

from __future__ import annotations

import io
from datetime import datetime

import pytest

from puma_env import memory
from train.evaluation import run_folder
from train.evaluation.specs import UsageError


def test_an_out_folder_made_for_the_run_that_cannot_be_written_into_is_removed(tmp_path, monkeypatch):
    monkeypatch.setattr(run_folder, "write_error", lambda folder: "No space left on device")
    out = tmp_path / "new" / "deeper"
    with pytest.raises(UsageError, match=r"cannot write into the folder \(No space left on device\)$"):
        run_folder.output_folder(out)
    assert list(tmp_path.iterdir()) == []  # the folder and its parent, both made for the run


def test_two_fresh_run_folders_made_in_one_second_are_two_folders(tmp_path, monkeypatch):
    class OneSecond(datetime):
        @classmethod
        def now(cls, tz=None):
            return cls(2026, 1, 2, 3, 4, 5)

    monkeypatch.setattr(run_folder, "datetime", OneSecond)
    first, second = run_folder.fresh_out_dir(tmp_path), run_folder.fresh_out_dir(tmp_path)
    assert [first.name, second.name] == ["eval-20260102-030405", "eval-20260102-030405-2"]
    assert first.is_dir() and second.is_dir()


def test_the_memory_available_is_meminfos_memavailable_in_bytes(monkeypatch):
    meminfo = "MemTotal:       16000000 kB\nMemFree:          100000 kB\nMemAvailable:    2048000 kB\n"
    opened = []
    monkeypatch.setattr(memory, "open", lambda path, **kw: opened.append(path) or io.StringIO(meminfo), raising=False)
    assert memory.available_memory() == 2048000 * 1024 and opened == ["/proc/meminfo"]
