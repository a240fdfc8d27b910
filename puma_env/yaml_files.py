"""Reading the project's YAML files (trajectory, controller, training and policy configs, path sets)
with one rule for their errors: ``PATH: not valid YAML (line L, column C: what)`` and ``PATH: cannot
read it (why)``, so the same mistake reads the same wherever a file is read, and names the file
(PyYAML alone names a string it was given ``<unicode string>``)."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml


class UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses a key given twice in one mapping (PyYAML keeps the last one
    silently: a second ``sac:`` section would drop the first's settings). A key that a merge
    (``<<: *anchor``) brings in may still be overridden."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        first: dict[object, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)
            try:
                seen = key in first
            except TypeError:  # an unhashable key: SafeLoader's own error names it
                continue
            if seen:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark,
                    f"found the key {key!r} twice (first on line {first[key] + 1})", key_node.start_mark,
                )  # fmt: skip
            first[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep)


# YAML 1.2's core-schema floats, [-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?, where PyYAML
# follows YAML 1.1: an exponent needs a dot and a signed power there (1.0e+9), so 1e-4, 6.0e7 and
# .5e3 read as strings where YAML 1.2 and every other reader see numbers. Only the forms with a dot
# or an exponent: a whole number (7) stays an int, and 1.2.3 matches neither. PyYAML's own resolvers
# come first (its .inf and .nan are YAML 1.2's, its 1_000.5 it keeps reading as a float).
UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:(?:\.[0-9]+|[0-9]+\.[0-9]*)(?:[eE][-+]?[0-9]+)?|[0-9]+[eE][-+]?[0-9]+)$"),
    list("-+.0123456789"),
)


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


def read_yaml_file(path: str | os.PathLike[str], loader: type[yaml.SafeLoader] = UniqueKeyLoader) -> Any:
    """The data of the YAML file ``path`` (None for an empty file); ``YAMLFileError`` naming the
    file when it cannot be read or is not YAML (a key given twice in one mapping included)."""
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
