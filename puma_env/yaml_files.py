"""Reading the project's YAML files (trajectory, controller, training and policy configs, path sets)
with one rule for their errors: ``PATH: not valid YAML (line L, column C: what)`` and ``PATH: cannot
read it (why)``, so the same mistake reads the same wherever a file is read, and names the file
(PyYAML alone names a string it was given ``<unicode string>``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml


class YAMLFileError(ValueError):
    """A YAML file that cannot be read or parsed; the message names the file."""


def yaml_error_text(error: yaml.YAMLError) -> str:
    """``line L, column C: problem`` of a PyYAML error (its one-line gist without the snippet)."""
    mark = getattr(error, "problem_mark", None)
    problem = getattr(error, "problem", None) or str(error)
    context = getattr(error, "context", None)
    what = " ".join(f"{context} {problem}".split()) if context else " ".join(str(problem).split())
    if mark is None:
        return what
    return f"line {mark.line + 1}, column {mark.column + 1}: {what}"


def read_yaml_file(path: str | os.PathLike[str], loader: type[yaml.SafeLoader] = yaml.SafeLoader) -> Any:
    """The data of the YAML file ``path`` (None for an empty file); ``YAMLFileError`` naming the
    file when it cannot be read or is not YAML."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise YAMLFileError(f"{path}: cannot read it ({error.strerror or error})") from None
    except UnicodeDecodeError as error:
        raise YAMLFileError(f"{path}: cannot read it (not UTF-8 text: {error.reason})") from None
    try:
        return yaml.load(text, Loader=loader)
    except yaml.YAMLError as error:
        raise YAMLFileError(f"{path}: not valid YAML ({yaml_error_text(error)})") from None
