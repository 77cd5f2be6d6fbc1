"""Errors raised by the planner package."""

from __future__ import annotations

from stability.errors import FieldError, WholeFileError, field_message


class PlannerError(Exception):
    """Base class of the planner package's errors."""


class PlannerInputError(PlannerError, FieldError):
    """An input to the planner (a name, a value, a file field) is invalid, worded and carrying
    ``field``, ``value`` and ``expected`` like every field error
    (:class:`stability.errors.FieldError`); ``detail`` adds a note in brackets.

    Attributes:
        field: The input's name or path (``segments[2].waypoints[0].q``).
        value: The value received.
        expected: What was expected, in words.
    """

    def __init__(self, field: str, value, expected: str, *, detail: str = "",
                 source: str | None = None) -> None:
        super().__init__(field, value, expected, source=source)
        self.detail = detail
        if detail:
            self.args = (f"{field_message(field, value, expected, source)} ({detail})",)

    def __reduce__(self):  # picklable with its detail
        return (_rebuild, (type(self), self.field, self.value, self.expected, self.detail,
                           self.source))


def _rebuild(cls, field, value, expected, detail, source):
    return cls(field, value, expected, detail=detail, source=source)


class UnknownPlannerError(PlannerInputError):
    """A planner name is not in the registry; the message lists the valid names."""


class PlanFileError(PlannerInputError):
    """A plan file (``rung.plan/1``) is unreadable or a field of it is malformed; ``field``
    is the path of the field inside the file."""


class UnreadablePlanFileError(WholeFileError, PlanFileError):
    """A plan file cannot be read as JSON at all; the message names the file and says why
    (:class:`stability.errors.WholeFileError`)."""

    detail = ""
