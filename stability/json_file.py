"""Reading JSON input files (stance files, pose files) with errors that name the file and
the place, for every rung layer."""

from __future__ import annotations

import json
import math
from pathlib import Path

from stability.errors import InputError

#: Deepest nesting of arrays and objects accepted; rung's files need 4 levels.
MAX_DEPTH = 64

#: Largest file read [bytes]; rung's stance and pose files are a few kB.
MAX_BYTES = 64 * 2**20


def read_json(path: str | Path, error: type[InputError], what: str = "file", *,
              max_bytes: int = MAX_BYTES):
    """Decoded JSON of ``path``.

    Unreadable, non-UTF-8, malformed, too deeply nested files or files larger than
    ``max_bytes``, the non-standard constants ``NaN`` and ``Infinity``, and numbers that
    overflow a double (``1e400``) raise ``error`` (called with the message alone) naming the
    file (and the line and column of a syntax error).
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise error(f"{path}: the {what} has {size} bytes, more than the {max_bytes} read")
        text = path.read_text(encoding="utf-8")
    except OSError as failure:
        reason = failure.strerror or str(failure)
        if path.is_dir():
            reason = "it is a directory"
        raise error(f"{path}: cannot read the {what}: {reason}") from failure
    except UnicodeDecodeError as failure:
        raise error(f"{path}: the {what} is not UTF-8 text: {failure.reason}") from failure
    return parse_json(text, error, source=str(path), what=what)


def parse_json(text: str, error: type[InputError], *, source: str, what: str = "file"):
    """Decoded JSON ``text`` with the checks of :func:`read_json`; ``source`` names it."""

    def constant(name: str):
        raise error(f"{source}: the {what} holds {name}, which JSON does not allow; use a number")

    def number(literal: str) -> float:
        value = float(literal)
        if math.isinf(value):
            raise error(
                f"{source}: the number {literal[:40]} in the {what} overflows a double "
                f"(at most about 1.8e308)"
            )
        return value

    try:
        data = json.loads(text, parse_constant=constant, parse_float=number)
    except json.JSONDecodeError as failure:
        raise error(
            f"{source}: not valid JSON at line {failure.lineno} column {failure.colno}: "
            f"{failure.msg}"
        ) from failure
    except RecursionError as failure:
        raise error(
            f"{source}: the {what} nests arrays or objects too deeply "
            f"(at most {MAX_DEPTH} levels are read)"
        ) from failure
    except ValueError as failure:  # error itself, or an integer of more than 4300 digits
        if isinstance(failure, error):
            raise
        raise error(f"{source}: the {what} holds an unreadable number: {failure}") from failure
    depth = _depth(data)
    if depth > MAX_DEPTH:
        raise error(
            f"{source}: the {what} nests arrays or objects {depth} levels deep "
            f"(at most {MAX_DEPTH} are read)"
        )
    return data


def _depth(data) -> int:
    """Nesting depth of decoded JSON (a scalar is 0), without recursion."""
    deepest = 0
    pending = [(data, 1)]
    while pending:
        item, level = pending.pop()
        if isinstance(item, dict):
            children = item.values()
        elif isinstance(item, list):
            children = item
        else:
            continue
        deepest = max(deepest, level)
        pending.extend((child, level + 1) for child in children)
    return deepest
