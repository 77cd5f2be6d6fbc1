"""Shared input checks: every public entry point validates through these, so messages agree."""

from __future__ import annotations

import math

import numpy as np

from stability.errors import StabilityInputError


def vector(name: str, value, size: int = 3) -> np.ndarray:
    """``value`` as a read-only float array of shape ``(size,)``; raise naming ``name``."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise StabilityInputError(
            f"{name} must be {size} numbers, got {value!r}"
        ) from error
    if array.shape != (size,):
        raise StabilityInputError(
            f"{name} must have shape ({size},), got shape {array.shape}: {value!r}"
        )
    if not np.all(np.isfinite(array)):
        raise StabilityInputError(f"{name} must be finite, got {array.tolist()}")
    array.setflags(write=False)
    return array


def positive(name: str, value, *, allow_inf: bool = False) -> float:
    """Return ``value`` as a float > 0, or raise naming ``name``."""
    number = real(name, value, allow_inf=allow_inf)
    if not number > 0.0:
        raise StabilityInputError(f"{name} must be > 0, got {number!r}")
    return number


def non_negative(name: str, value) -> float:
    """Return ``value`` as a finite float >= 0, or raise naming ``name``."""
    number = real(name, value)
    if number < 0.0:
        raise StabilityInputError(f"{name} must be >= 0, got {number!r}")
    return number


def real(name: str, value, *, allow_inf: bool = False) -> float:
    """Return ``value`` as a float that is not NaN (nor infinite unless allowed)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise StabilityInputError(f"{name} must be a number, got {value!r}")
    number = float(value)
    if math.isnan(number) or (math.isinf(number) and not allow_inf):
        raise StabilityInputError(f"{name} must be a finite number, got {number!r}")
    return number


def whole(name: str, value, *, minimum: int) -> int:
    """Return ``value`` as an int >= ``minimum``, or raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise StabilityInputError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise StabilityInputError(f"{name} must be >= {minimum}, got {value!r}")
    return int(value)
