"""Bisection on a monotone yes/no question, shared by the experiments."""

from __future__ import annotations

from collections.abc import Callable


def bisect(
    holds: Callable[[float], bool], low: float, high: float, tolerance: float
) -> tuple[float | None, float | None]:
    """Bracket where a monotone predicate switches from true (at ``low``) to false.

    Args:
        holds: The predicate; true at small arguments, false at large ones.
        low: Start of the interval searched.
        high: End of the interval searched (> ``low``).
        tolerance: Stop when the bracket is this narrow.

    Returns:
        ``(last_true, first_false)``; ``(high, None)`` when it is true over the whole interval
        and ``(None, low)`` when it is false already at ``low``.
    """
    if not holds(low):
        return None, low
    if holds(high):
        return high, None
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        if holds(middle):
            low = middle
        else:
            high = middle
    return low, high
