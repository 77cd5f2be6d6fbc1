"""Errors raised by the web viewer."""

from __future__ import annotations

try:  # the shared bad-input marker of every layer
    from stability.errors import InputError as _InputBase
except ImportError:  # pragma: no cover - a stability without the shared marker
    _InputBase = ValueError


class WebError(Exception):
    """Base class of the web package's errors."""


class ViewerInputError(WebError, _InputBase):
    """An input of the viewer (a plan or replay file field, a host, a port) is invalid.

    Attributes:
        field: The offending field, option or file.
        value: The value received.
        expected: What was expected, in words.
    """

    def __init__(self, field: str, value, expected: str) -> None:
        shown = repr(value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        Exception.__init__(self, f"{field} = {shown}: expected {expected}")
        self.field = field
        self.value = value
        self.expected = expected
        self.source = None


class PortInUseError(ViewerInputError):
    """The requested port is taken on the requested host."""
