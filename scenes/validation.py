"""Typed reading of TOML tables into frozen dataclasses, with one error wording for every field.

A config dataclass lists its fields with types (float, int, bool, str, tuples of floats, nested
config dataclasses, or ``X | None``) and checks value ranges in ``__post_init__`` through
:func:`require`. :func:`from_table` rejects unknown keys and wrong types and re-raises range
errors with the file and the full key path, so every message reads
``<file>: <key.path> = <value>: expected <what>``: the wording of
:func:`stability.validation.field_message`, which every layer shares.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from pathlib import Path

from scenes.errors import ScenesError
from stability.errors import FieldError as _FieldError
from stability.errors import InputError, field_message
from stability.validation import require as _require

__all__ = [
    "FieldError",
    "describe",
    "field_message",
    "finite",
    "from_table",
    "located",
    "read_toml",
    "require",
    "to_table",
]


class FieldError(ScenesError, _FieldError):
    """A field value is out of range; raised in ``__post_init__``, located by :func:`from_table`.

    ``FieldError(key, value, expected)``; carries ``.field`` (``.key`` is an alias), ``.value``
    and ``.expected``.
    """


def require(condition: bool, key: str, value, expected: str) -> None:
    """Raise :class:`FieldError` for ``key`` unless ``condition`` holds."""
    _require(condition, key, value, expected, error=FieldError)


def finite(value: float) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


def located(error_class: type[InputError], source: str, key: str, value, expected: str):
    """An error of ``error_class`` naming the source file, key path, value and expectation."""
    return error_class.for_field(key, value, expected, source=source)


def describe(kind) -> str:
    """A reader's name for a field type."""
    if kind is float:
        return "a number"
    if kind is int:
        return "an integer"
    if kind is bool:
        return "true or false"
    if kind is str:
        return "a string"
    origin = typing.get_origin(kind)
    if origin is tuple:
        args = typing.get_args(kind)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {describe(args[0]).removeprefix('a ').removeprefix('an ')}s"
        return f"a list of {len(args)} numbers"
    if dataclasses.is_dataclass(kind):
        return "a table"
    return str(kind)


def _convert(kind, value, key: str, source: str, error_class):
    """``value`` as ``kind``, or raise naming ``key``."""
    origin = typing.get_origin(kind)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(kind) if a is not type(None)]
        return _convert(args[0], value, key, source, error_class)
    wrong = located(error_class, source, key, value, describe(kind))
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise wrong
        if isinstance(value, int) and abs(value) > 1e300:
            raise located(error_class, source, key, value, "a number within +-1e300")
        return float(value)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise wrong
        return value
    if kind is bool:
        if not isinstance(value, bool):
            raise wrong
        return value
    if kind is str:
        if not isinstance(value, str):
            raise wrong
        return value
    if origin is tuple:
        args = typing.get_args(kind)
        if not isinstance(value, (list, tuple)):
            raise wrong
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(
                _convert(args[0], item, f"{key}[{i}]", source, error_class)
                for i, item in enumerate(value)
            )
        if len(value) != len(args):
            raise wrong
        return tuple(
            _convert(arg, item, f"{key}[{i}]", source, error_class)
            for i, (arg, item) in enumerate(zip(args, value, strict=True))
        )
    if dataclasses.is_dataclass(kind):
        if not isinstance(value, dict):
            raise wrong
        return from_table(kind, value, source=source, prefix=key, error_class=error_class)
    raise TypeError(f"unsupported config field type {kind!r} for {key}")


def from_table(cls, table: dict, *, source: str, prefix: str = "", error_class=FieldError):
    """Build the config dataclass ``cls`` from a TOML table, validating every key.

    Args:
        cls: A frozen dataclass whose fields all have defaults.
        table: The parsed TOML table.
        source: Name of the file (or "--set") for messages.
        prefix: Key path of ``table`` ("" for the top level).
        error_class: The input error class to raise (a subclass of ScenesError and
            stability.InputError).
    """
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    path = f"{prefix}." if prefix else ""
    for key in table:
        if key not in names:
            raise error_class(
                f"{source}: unknown key {path}{key!s}; valid keys"
                f"{' in [' + prefix + ']' if prefix else ''}: {', '.join(names)}"
            )
    values = {
        key: _convert(hints[key], value, f"{path}{key}", source, error_class)
        for key, value in table.items()
    }
    try:
        return cls(**values)
    except InputError as error:
        if error.field is None:
            raise
        raise located(
            error_class, source, f"{path}{error.field}", error.value, error.expected
        ) from error


def to_table(config) -> dict:
    """A config dataclass as nested plain data (tuples as lists, None left out)."""
    result = {}
    for item in dataclasses.fields(config):
        value = getattr(config, item.name)
        if value is None:
            continue
        if dataclasses.is_dataclass(value):
            value = to_table(value)
        elif isinstance(value, tuple):
            value = [list(v) if isinstance(v, tuple) else v for v in value]
        result[item.name] = value
    return result


def read_toml(path: Path, error_class) -> dict:
    """Parse a TOML file, wrapping read and syntax errors in ``error_class``."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    try:
        with open(path, "rb") as stream:
            return tomllib.load(stream)
    except OSError as error:
        raise error_class(f"cannot read {path}: {error.strerror}") from error
    except tomllib.TOMLDecodeError as error:
        raise error_class(f"{path}: not valid TOML: {error}") from error
    except RecursionError as error:
        raise error_class(f"{path}: arrays or tables nest too deeply to read") from error
