"""Errors raised by the planner package."""

from __future__ import annotations

try:  # the shared bad-input marker of every layer (stability.errors), once it exists
    from stability.errors import InputError as _InputBase
except ImportError:  # pragma: no cover - older stability without the shared marker
    _InputBase = ValueError


class PlannerError(Exception):
    """Base class of the planner package's errors."""


class PlannerInputError(PlannerError, _InputBase):
    """An input to the planner (a name, a value, a file field) is invalid.

    Attributes:
        field: The input's name or path (``segments[2].waypoints[0].q``).
        value: The value received.
        expected: What was expected, in words.
    """

    def __init__(self, field: str, value, expected: str, *, detail: str = "") -> None:
        shown = _shorten(value)
        message = f"{field} = {shown}: expected {expected}"
        if detail:
            message += f" ({detail})"
        super().__init__(message)
        self.field = field
        self.value = value
        self.expected = expected


class UnknownPlannerError(PlannerInputError):
    """A planner name is not in the registry; the message lists the valid names."""


class PlanFileError(PlannerInputError):
    """A plan file (``rung.plan/1``) is unreadable or a field of it is malformed; ``field``
    is the path of the field inside the file."""


def _shorten(value, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
