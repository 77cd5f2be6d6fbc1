"""Input checks with one wording for every rung layer.

Every bad field reads ``<field> = <value>: expected <what>`` (prefixed by the file or
option it came from when known) and the error carries ``.field``, ``.value`` and
``.expected`` (see :class:`stability.errors.InputError`). stability's own entry points use the
typed helpers below; the other layers pass their own error class (a subclass of
:class:`~stability.errors.InputError`) to :func:`require` or to the helpers' ``error``.

The physical bounds refuse numbers no robot stance has and that would overflow or swamp the
solvers in double precision (a 1e308 mass makes ``m g`` infinite; a contact normal of norm
1e308 overflows to a zero direction).
"""

from __future__ import annotations

import math

import numpy as np

from stability.errors import InputError, StabilityInputError, field_message

#: Largest magnitude of any vector entry [m, m/s^2, N, N m]: far beyond any robot's scale, and
#: small enough that squares and cross products of such entries stay finite.
MAX_MAGNITUDE = 1e9

#: Largest coordinate of a position (a contact point, a CoM) [m]: 10 km from the origin.
MAX_POSITION = 1e4

#: Largest mass [kg]: 100 t, heavier than any legged machine built.
MAX_MASS = 1e5

#: Largest friction coefficient [-]: measured dry-contact coefficients stay below about 2;
#: beyond 10 the friction pyramid is a half-space for every practical purpose.
MAX_FRICTION = 10.0

__all__ = [
    "MAX_FRICTION",
    "MAX_MAGNITUDE",
    "MAX_MASS",
    "MAX_POSITION",
    "field_message",
    "friction_coefficient",
    "non_negative",
    "point",
    "positive",
    "real",
    "relocated",
    "require",
    "robot_mass",
    "vector",
    "whole",
]


def relocated(error: InputError, error_class: type[InputError], source: str) -> InputError:
    """``error`` as an ``error_class`` that names ``source`` (the file or option the input came
    from): a field error keeps its field, value and expectation; another error is prefixed."""
    if error.field is not None:
        return error_class.for_field(error.field, error.value, error.expected, source=source)
    return error_class(f"{source}: {error}")


def require(
    condition: bool,
    field: str,
    value,
    expected: str,
    *,
    error: type[InputError] = StabilityInputError,
) -> None:
    """Raise ``error`` about ``field`` (worded by :func:`field_message`) unless ``condition``."""
    if not condition:
        raise error.for_field(field, value, expected)


def vector(
    name: str,
    value,
    size: int = 3,
    *,
    bound: float = MAX_MAGNITUDE,
    unit: str = "",
    error: type[InputError] = StabilityInputError,
) -> np.ndarray:
    """``value`` as a read-only float array of shape ``(size,)`` whose entries lie within
    ``+-bound`` [``unit``]; raise ``error`` naming ``name``."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as failure:
        raise error.for_field(name, value, f"an array of shape ({size},)") from failure
    if array.shape != (size,):
        raise error.for_field(name, value, f"an array of shape ({size},)")
    # One comparison rejects NaN, infinities and overflow-prone magnitudes alike (in float
    # arithmetic: for a few entries, numpy's calls would cost more than the comparisons).
    entries = array.tolist()
    if not all(-bound <= entry <= bound for entry in entries):
        if not all(map(math.isfinite, entries)):
            raise error.for_field(name, entries, "finite numbers")
        limit = f"{bound:g} {unit}".rstrip()
        raise error.for_field(name, array.tolist(), f"numbers within +-{limit}")
    array.setflags(write=False)
    return array


def real(
    name: str,
    value,
    *,
    allow_inf: bool = False,
    maximum: float | None = None,
    error: type[InputError] = StabilityInputError,
) -> float:
    """Return ``value`` as a float that is not NaN (nor infinite unless allowed), at most
    ``maximum`` in magnitude when given."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise error.for_field(name, value, "a number")
    try:
        number = float(value)
    except OverflowError as failure:  # an int beyond 1.8e308
        raise error.for_field(name, value, "a finite number") from failure
    if math.isnan(number) or (math.isinf(number) and not allow_inf):
        raise error.for_field(name, number, "a finite number")
    if maximum is not None and abs(number) > maximum:
        raise error.for_field(name, number, f"a number of magnitude <= {maximum:g}")
    return number


def positive(
    name: str,
    value,
    *,
    allow_inf: bool = False,
    maximum: float | None = None,
    error: type[InputError] = StabilityInputError,
) -> float:
    """Return ``value`` as a float > 0 (and <= ``maximum`` when given), or raise naming it."""
    number = real(name, value, allow_inf=allow_inf, maximum=maximum, error=error)
    if not number > 0.0:
        raise error.for_field(name, number, "a number > 0")
    return number


def non_negative(
    name: str,
    value,
    *,
    maximum: float | None = None,
    error: type[InputError] = StabilityInputError,
) -> float:
    """Return ``value`` as a finite float >= 0 (and <= ``maximum`` when given)."""
    number = real(name, value, maximum=maximum, error=error)
    if number < 0.0:
        raise error.for_field(name, number, "a number >= 0")
    return number


def whole(
    name: str,
    value,
    *,
    minimum: int,
    maximum: int | None = None,
    error: type[InputError] = StabilityInputError,
) -> int:
    """Return ``value`` as an int >= ``minimum`` (and <= ``maximum`` when given)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise error.for_field(name, value, "an integer")
    if value < minimum:
        raise error.for_field(name, value, f"an integer >= {minimum}")
    if maximum is not None and value > maximum:
        raise error.for_field(name, value, f"an integer <= {maximum}")
    return int(value)


def robot_mass(name: str, value, *, error: type[InputError] = StabilityInputError) -> float:
    """A robot mass [kg]: > 0 and at most :data:`MAX_MASS`."""
    number = positive(name, value, error=error)
    if number > MAX_MASS:
        raise error.for_field(
            name, number,
            f"a mass of at most {MAX_MASS:.0e} kg (100 t, heavier than any legged machine)",
        )
    return number


def point(name: str, value, *, error: type[InputError] = StabilityInputError) -> np.ndarray:
    """A point [m], shape (3,), every coordinate within +-:data:`MAX_POSITION`."""
    return vector(name, value, bound=MAX_POSITION, unit="m", error=error)


def friction_coefficient(
    name: str, value, *, error: type[InputError] = StabilityInputError
) -> float:
    """A Coulomb friction coefficient [-]: >= 0 and at most :data:`MAX_FRICTION`."""
    number = non_negative(name, value, error=error)
    if number > MAX_FRICTION:
        raise error.for_field(
            name, number,
            f"a coefficient of at most {MAX_FRICTION:g} (dry friction stays below about 2)",
        )
    return number
