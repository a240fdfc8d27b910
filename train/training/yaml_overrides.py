"""The raw YAML side of a ``puma-train`` config: reading the file and ``--set KEY.PATH=VALUE``
overrides, before ``train.training.config`` validates the result into its typed dataclasses.

Files are read with ``puma_env.yaml_files.read_yaml_file``, so a broken file is reported as
``PATH: not valid YAML (line L, column C: what)`` like every other YAML file of the project."""

from __future__ import annotations

import copy
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from puma_env.yaml_files import UniqueKeyLoader, read_yaml_file, yaml_error_text

_KEY_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"sac.learning_rate=1e-4"`` -> ``(["sac", "learning_rate"], "1e-4")`` (the value read as YAML)."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not _KEY_RE.match(key):
        raise ValueError(f"--set expects KEY.PATH=VALUE (e.g. sac.learning_rate=1e-4), got {text!r}")
    try:
        value = yaml.load(raw, Loader=UniqueKeyLoader) if raw.strip() else None
    except yaml.YAMLError as error:
        raise ValueError(f"--set {key}: the value {raw!r} is not valid YAML ({yaml_error_text(error)})") from None
    return key.split("."), value


def apply_overrides(data: Mapping[str, Any], overrides: Sequence[str]) -> dict[str, Any]:
    """A copy of the raw config ``data`` with each ``KEY.PATH=VALUE`` override set."""
    result: dict[str, Any] = copy.deepcopy(dict(data))
    for text in overrides:
        keys, value = parse_override(text)
        node = result
        for depth, key in enumerate(keys[:-1]):
            child = node.get(key)
            if child is None:
                child = node[key] = {}
            elif not isinstance(child, dict):
                section = ".".join(keys[: depth + 1])
                raise ValueError(f"--set {'.'.join(keys)}: '{section}' holds {child!r}, not a section")
            node = child
        node[keys[-1]] = value
    return result


def read_yaml(path: str | Path) -> dict[str, Any]:
    """The raw mapping of a YAML config file (empty file: empty mapping); a ``ValueError`` that
    names the file (and the line, for a YAML error or a key given twice) when it cannot be read or
    is not a mapping."""
    data = read_yaml_file(path)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError(f"{Path(path)}: expected a mapping of config keys at the top level, got {data!r}")
    return data
