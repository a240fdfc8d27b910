"""Plain YAML data to typed, frozen dataclasses and back, with errors that name the dotted path.

``from_mapping(cls, data)`` builds ``cls`` field by field from its type hints (bool, int, float,
str, None, ``Literal``, unions, tuples, dicts or frozen ``Mapping``s with string keys and nested
dataclasses), rejecting an unknown key or a wrong value with a ``ValueError`` that names the key's
dotted path and what it takes; ``to_dict`` is its inverse and ``reference`` lists every key with its
type and default.
"""

from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import fields
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

from puma_env.validation import number_rule


class Section:
    """Marks a dataclass whose own ``ValueError`` messages begin with the failing field's name, so
    ``from_mapping`` only puts the section's dotted path in front. Another dataclass (one that words
    its messages its own way) gets ``path: `` in front instead."""


def fail(name: str, expected: str, value: object) -> typing.NoReturn:
    """A refused value in the library's one wording (``puma_env.validation``): ``NAME must be
    EXPECTED, got VALUE``, NAME being the key's dotted path."""
    raise ValueError(f"{name} must be {expected}, got {value!r}")


class FrozenMapping(Mapping[str, Any]):
    """A mapping that cannot change, nor can anything in it: nested mappings are ``FrozenMapping``s
    too and lists tuples (a copy: the caller's data is not shared). Equal to a plain mapping of the
    same items, hashable, and picklable (a ``SubprocVecEnv`` worker gets its config pickled)."""

    __slots__ = ("_items",)

    def __init__(self, data: Mapping[str, Any]) -> None:
        object.__setattr__(self, "_items", {key: frozen(value) for key, value in data.items()})

    def __getitem__(self, key: str) -> Any:
        return self._items[key]

    def __iter__(self) -> typing.Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __eq__(self, other: object) -> bool:  # a plain mapping's lists equal the tuples here
        return isinstance(other, Mapping) and to_dict(self) == to_dict(other)

    def __hash__(self) -> int:
        return hash(frozenset(self._items.items()))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"a FrozenMapping cannot change (setting {name!r})")

    def __reduce__(self) -> tuple[type, tuple[dict[str, Any]]]:
        return FrozenMapping, (self._items,)

    def __repr__(self) -> str:
        return repr(to_dict(self))


def frozen(value: Any) -> Any:
    """``value`` with every mapping in it a ``FrozenMapping`` and every list a tuple."""
    if isinstance(value, Mapping):
        return value if isinstance(value, FrozenMapping) else FrozenMapping(value)
    if isinstance(value, (list, tuple)):
        return tuple(frozen(v) for v in value)
    return value


_PLURAL = {int: "whole numbers", float: "numbers", str: "strings"}


def type_name(tp: Any) -> str:
    """How an error message names what a field of type ``tp`` takes."""
    origin = get_origin(tp)
    if origin is Literal:
        return f"one of {list(get_args(tp))}"
    if origin in (Union, types.UnionType):
        return " or ".join(type_name(a) for a in get_args(tp))
    if tp is type(None):
        return "null"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    if origin is tuple:
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_PLURAL.get(args[0], type_name(args[0]))}"
        if len(set(args)) == 1:
            return f"a list of {len(args)} {_PLURAL.get(args[0], type_name(args[0]))}"
        return f"a list of {len(args)} ({', '.join(type_name(a) for a in args)})"
    if origin in (dict, Mapping):
        return "a mapping"
    return {bool: "true or false", int: "a whole number", float: number_rule(), str: "a string"}.get(tp, str(tp))


def _convert(tp: Any, value: Any, path: str) -> Any:
    origin = get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        return from_mapping(tp, value, path)
    if origin is Literal:
        if value in get_args(tp) and isinstance(value, str):
            return value
        fail(path, type_name(tp), value)
    if origin in (Union, types.UnionType):
        for option in get_args(tp):
            try:
                return _convert(option, value, path)
            except ValueError:
                continue
        fail(path, type_name(tp), value)
    if tp is type(None):
        if value is None:
            return None
        fail(path, "null", value)
    if tp is bool:
        if isinstance(value, bool):
            return value
        fail(path, type_name(bool), value)
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        fail(path, type_name(int), value)
    if tp is float:
        return _to_float(value, path)
    if tp is str:
        if isinstance(value, str):
            return value
        fail(path, "a string", value)
    if origin is tuple:
        return _to_tuple(tp, value, path)
    if origin in (dict, Mapping):
        if isinstance(value, Mapping) and all(isinstance(k, str) for k in value):
            return dict(value) if origin is dict else frozen(value)
        fail(path, "a mapping with string keys", value)
    raise TypeError(f"{path}: config field type {tp!r} is not supported")  # a bug in this module


def _to_float(value: Any, path: str) -> float:
    number: float | None = None
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        number = float(value)
    elif isinstance(value, str):  # YAML 1.1 reads 3e-4 as a string
        try:
            number = float(value)
        except ValueError:
            number = None
    if number is None or not math.isfinite(number):
        fail(path, number_rule(), value)
    return number


def _to_tuple(tp: Any, value: Any, path: str) -> tuple[Any, ...]:
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        fail(path, type_name(tp), value)
    args = get_args(tp)
    if len(args) == 2 and args[1] is Ellipsis:
        element_types = [args[0]] * len(value)
    elif len(args) == len(value):
        element_types = list(args)
    else:
        fail(path, type_name(tp), value)
    return tuple(_convert(t, v, f"{path}[{i}]") for i, (t, v) in enumerate(zip(element_types, value, strict=True)))


def from_mapping(cls: type, data: Any, path: str = "") -> Any:
    """Build the frozen dataclass ``cls`` from plain data; ``path`` is its dotted prefix in errors."""
    where = f"'{path}'" if path else "the top level"
    valid = [f.name for f in fields(cls)]
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        fail(path or "config", f"a mapping with keys {valid}", data)
    unknown = [key for key in data if key not in valid]
    if unknown:
        key = unknown[0]
        dotted = f"{path}.{key}" if path else str(key)
        raise ValueError(f"unknown config key '{dotted}'; valid keys at {where}: {', '.join(valid)}")
    hints = get_type_hints(cls)
    prefix = f"{path}." if path else ""
    kwargs = {key: _convert(hints[key], value, prefix + key) for key, value in data.items()}
    try:
        return cls(**kwargs)
    except ValueError as error:
        if issubclass(cls, Section):
            raise ValueError(f"{prefix}{error}") from None
        raise ValueError(f"{path}: {error}") from None


def to_dict(config: Any) -> Any:
    """Plain YAML-safe data of a config (tuples as lists), the inverse of ``from_mapping``."""
    if dataclasses.is_dataclass(config) and not isinstance(config, type):
        return {f.name: to_dict(getattr(config, f.name)) for f in fields(config)}
    if isinstance(config, (list, tuple)):
        return [to_dict(v) for v in config]
    if isinstance(config, Mapping):
        return {k: to_dict(v) for k, v in config.items()}
    return config


def reference(cls: type, path: str = "") -> list[str]:
    """One line per config key: dotted path, type and default (for ``--help``)."""
    lines: list[str] = []
    hints = get_type_hints(cls)
    for f in fields(cls):
        dotted = f"{path}{f.name}"
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            lines.extend(reference(tp, dotted + "."))
            continue
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        lines.append(f"{dotted} ({type_name(tp)}; default {json.dumps(to_dict(default))})")
    return lines
