"""Errors raised by the web viewer."""

from __future__ import annotations

from stability.errors import FieldError, WholeFileError


class WebError(Exception):
    """Base class of the web package's errors."""


class ViewerInputError(WebError, FieldError):
    """An input of the viewer (a plan or replay file field, a host, a port) is invalid; worded
    and carrying ``field``, ``value``, ``expected`` like every field error
    (:class:`stability.errors.FieldError`)."""


class PortInUseError(ViewerInputError):
    """The requested port is taken on the requested host."""


class UnreadableReplayFileError(WholeFileError, ViewerInputError):
    """A replay file (``rung replay --json``'s output) cannot be read as JSON at all; the
    message names the file and says why (:class:`stability.errors.WholeFileError`)."""
