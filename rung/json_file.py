"""Reading JSON input files with errors that name the file and the place."""

from __future__ import annotations

import json
from pathlib import Path

from rung.errors import RungError


def read_json(path: str | Path, error: type[RungError], what: str = "file"):
    """Decoded JSON of ``path``; unreadable or malformed files raise ``error`` naming the file
    (and the line and column of a syntax error)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as failure:
        raise error(f"{path}: cannot read the {what}: {failure.strerror}") from failure
    except UnicodeDecodeError as failure:
        raise error(f"{path}: the {what} is not UTF-8 text: {failure.reason}") from failure
    try:
        return json.loads(text)
    except json.JSONDecodeError as failure:
        raise error(
            f"{path}: not valid JSON at line {failure.lineno} column {failure.colno}: "
            f"{failure.msg}"
        ) from failure
