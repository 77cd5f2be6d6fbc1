"""Errors raised by the stability package."""

from rung.errors import RungError


class StabilityError(RungError):
    """Base class of the stability package's errors."""


class StabilityInputError(StabilityError, ValueError):
    """An input (a contact field, a CoM, a mass, a limit, a JSON field) is invalid.

    The message names the field, the value received and what was expected.
    """


class UnknownMethodError(StabilityInputError):
    """A method name is not in the registry; the message lists the valid names."""


class TooManyVerticesError(StabilityError):
    """An explicit Minkowski sum would exceed the configured vertex budget."""


class NotApplicableError(StabilityInputError):
    """The method does not apply to these contacts (ZMP on non-coplanar contacts)."""
