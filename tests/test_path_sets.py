"""``python -m train.path_sets``: bad arguments are one usage line before any path is drawn, the
file is written whole or not at all, the paths of a set differ, the command in the shipped test set's
header writes its paths again, and ``load_path_set`` checks every path."""

from __future__ import annotations

import re

import pytest
from messages import usage_line

from puma_env.yaml_files import read_yaml_file
from train import path_sets

PROG = "python -m train.path_sets"


@pytest.mark.parametrize(
    ("out", "options", "message"),
    [
        ("set.yaml", ["--count", "0", "--seed", "1"], "--count must be a whole number >= 1, got 0"),
        ("set.yaml", ["--count", "1", "--seed", "-1"], "--seed must be a whole number >= 0, got -1"),
        ("", ["--count", "1", "--seed", "1"], "out must be a non-empty file name, got ''"),
        (" ", ["--count", "1", "--seed", "1"], "out must be a non-empty file name, got ' '"),
        (
            "{tmp}/a-file/set.yaml",
            ["--count", "1", "--seed", "1"],
            "out {tmp}/a-file/set.yaml: {tmp}/a-file is a file, not a folder",
        ),
        ("{tmp}", ["--count", "1", "--seed", "1"], "out {tmp} is a folder; give a file path"),
    ],
)
def test_bad_arguments_are_one_line_before_any_path_is_drawn(out, options, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(path_sets, "draw_path_set", lambda *a: pytest.fail("drew paths"))
    (tmp_path / "a-file").write_text("")
    line = usage_line(path_sets.main, [out.format(tmp=tmp_path), *options], capsys)
    assert line == f"{PROG}: error: {message.format(tmp=tmp_path)}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]


def test_the_file_is_written_whole_or_not_at_all(tmp_path, capsys, monkeypatch):
    out = tmp_path / "sets" / "set.yaml"
    assert path_sets.main([str(out), "--seed", "900001", "--count", "1"]) == 0
    assert read_yaml_file(out)["count"] == 1 and len(path_sets.load_path_set(out)) == 1
    written = out.read_text()

    def disk_full(*_args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("os.replace", disk_full)
    line = usage_line(path_sets.main, [str(out), "--seed", "900002", "--count", "1"], capsys)
    assert line == f"{PROG}: error: out {out}: cannot write it (No space left on device)"
    assert out.read_text() == written and [p.name for p in out.parent.iterdir()] == ["set.yaml"]


def test_the_paths_of_a_drawn_set_differ_from_each_other():
    paths = path_sets.draw_path_set(900001, 4)
    assert all(a != b for k, a in enumerate(paths) for b in paths[k + 1 :])


def test_the_command_in_the_test_sets_header_writes_the_shipped_paths(tmp_path, capsys, monkeypatch):
    shipped = path_sets.TEST_SET
    header = shipped.read_text(encoding="utf-8").splitlines()[2]
    prefix = f"#   {PROG} "
    assert header.startswith(prefix), header
    out, *options = header.removeprefix(prefix).split()
    assert out == "configs/paths/test.yaml" and shipped.as_posix().endswith(out)
    monkeypatch.chdir(tmp_path)  # the same relative path, written below tmp_path
    assert path_sets.main([out, *options]) == 0
    assert read_yaml_file(tmp_path / out) == read_yaml_file(shipped)


def test_a_path_out_of_reach_in_a_set_is_refused_naming_the_file_and_its_index(tmp_path):
    path = tmp_path / "far.yaml"
    path.write_text("paths:\n- {type: circle, center: [1.5, 0.35], radius: 0.1}\n", encoding="utf-8")
    with pytest.raises(ValueError, match=f"^{re.escape(f'{path}: paths[0]: ')}.*out of reach"):
        path_sets.load_path_set(path)
