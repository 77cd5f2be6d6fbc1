"""Errors raised by the stability package, and :class:`InputError`, the mark of bad input that
every rung layer's input errors share.

Two kinds of error leave a rung layer on purpose: bad input (a file, a field, an option the
caller can fix; an :class:`InputError`) and internal failures (a solver, qhull, the IK or the
simulator failed on valid input; everything else). The command line exits 2 for the first and
3 for the second.
"""

from __future__ import annotations

import reprlib

_SHOWN = reprlib.Repr()
_SHOWN.maxstring = 60
_SHOWN.maxother = 60
_SHOWN.maxlist = 8
_SHOWN.maxtuple = 8
_SHOWN.maxdict = 8


def shown(value) -> str:
    """``repr(value)``, shortened when long (a 10,000-element list prints as its first items)."""
    return _SHOWN.repr(value)


def field_message(field: str, value, expected: str, source: str | None = None) -> str:
    """The one wording of a bad field, in every layer:
    ``[<source>: ]<field> = <value>: expected <expected>``."""
    text = f"{field} = {shown(value)}: expected {expected}"
    return f"{source}: {text}" if source else text


class InputError(ValueError):
    """Bad input in any rung layer (a file, a field, an option): the command line exits 2.

    Each layer's input errors subclass it. An error about one field carries it as attributes:
    ``field`` (its name or key path, ``ladder.rung_spacing``), ``value`` (what was given),
    ``expected`` (what would be valid) and ``source`` (the file or option it came from, or
    None); they are None for other input errors.
    """

    def __init__(
        self,
        message: str,
        *,
        field: str | None = None,
        value=None,
        expected: str | None = None,
        source: str | None = None,
    ) -> None:
        super().__init__(message)
        self.field = field
        self.value = value
        self.expected = expected
        self.source = source

    @classmethod
    def for_field(cls, field: str, value, expected: str, *, source: str | None = None):
        """An error of this class about ``field``, worded by :func:`field_message`."""
        return cls(
            field_message(field, value, expected, source),
            field=field,
            value=value,
            expected=expected,
            source=source,
        )

    @property
    def key(self) -> str | None:
        """Alias of :attr:`field` (the name scenes' field errors used)."""
        return self.field


class FieldError(InputError):
    """One field is invalid: built from ``(field, value, expected)``, the message worded by
    :func:`field_message`. Layers subclass it for errors raised in ``__post_init__`` and
    located (given the file and the full key path) by their readers."""

    def __init__(self, field: str, value, expected: str, *, source: str | None = None) -> None:
        super().__init__(
            field_message(field, value, expected, source),
            field=field,
            value=value,
            expected=expected,
            source=source,
        )

    @classmethod
    def for_field(cls, field: str, value, expected: str, *, source: str | None = None):
        return cls(field, value, expected, source=source)

    def __reduce__(self):  # picklable across process pools despite the signature
        return (_rebuild_field_error, (type(self), self.field, self.value, self.expected,
                                       self.source))


def _rebuild_field_error(cls, field, value, expected, source):
    return cls(field, value, expected, source=source)


class WholeFileError:
    """Mixin of a :class:`FieldError` subclass for a file that cannot be read as JSON at all
    (missing, a directory, too large, not UTF-8, malformed, nested too deeply, or holding
    ``NaN``, ``Infinity`` or an overflowing number), not a bad field of it: built from the
    message alone, as :func:`stability.json_file.read_json` raises it; ``field``, ``value``
    and ``expected`` are None. List it first: ``class E(WholeFileError, SomeFieldError)``."""

    def __init__(self, message: str) -> None:
        InputError.__init__(self, message)

    def __reduce__(self):  # picklable with its message
        return (type(self), (str(self),))


class StabilityError(Exception):
    """Base class of the stability package's errors."""


class StabilityInputError(StabilityError, InputError):
    """An input (a contact field, a CoM, a mass, a limit, a JSON field) is invalid.

    The message names the field, the value received and what was expected.
    """


class UnknownMethodError(StabilityInputError):
    """A method name is not in the registry; the message lists the valid names."""


class TooManyVerticesError(StabilityError):
    """An explicit Minkowski sum would exceed the configured vertex budget: a refusal on valid
    input (``rung check`` reports it as "refused"), not bad input."""


class NotApplicableError(StabilityError, ValueError):
    """The method does not apply to these valid contacts (ZMP on non-coplanar contacts):
    ``rung check`` reports it as "not applicable", not as bad input."""


class UnknownEffectorError(StabilityInputError):
    """An effector limit names an effector that no contact belongs to (often a misspelling).

    Attributes ``name`` (the unknown effector), ``known`` (the contacts' effectors) and
    ``suggestion`` (the closest known name, or None).
    """

    def __init__(self, message: str, *, name: str, known: tuple[str, ...],
                 suggestion: str | None) -> None:
        super().__init__(message, field=f"effector_limits[{name!r}]", value=name,
                         expected=f"one of {', '.join(known)}")
        self.name = name
        self.known = known
        self.suggestion = suggestion


class SolverError(StabilityError):
    """An LP or QP solver failed on valid input, or returned an answer that fails its check
    (an internal failure: the command line exits 3)."""
