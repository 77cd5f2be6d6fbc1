"""Typed option values, checked while the command line is parsed (before any work starts).

Light on purpose: only the standard library, so building the parser (``rung --help``) imports
nothing heavy. A bad value exits with status 2 and a message naming the option, the value and
the valid range, as every rung error does.
"""

from __future__ import annotations

import argparse
import math


def bounded_float(
    low: float,
    high: float,
    *,
    unit: str,
    include_low: bool = False,
    reason: str = "",
):
    """An argparse ``type``: a finite float in ``(low, high]`` (``[low, high]`` when
    ``include_low``) [``unit``]; ``reason`` says why the bound (printed on a bad value)."""
    opening = "[" if include_low else "("

    def parse(text: str) -> float:
        expected = f"a number in {opening}{low:g}, {high:g}] {unit}".rstrip()
        if reason:
            expected += f" ({reason})"
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}") from None
        inside = low <= value if include_low else low < value
        if not (math.isfinite(value) and inside and value <= high):
            raise argparse.ArgumentTypeError(f"{text}: expected {expected}")
        return value

    parse.__name__ = "number"  # argparse names the type in some messages
    return parse


def bounded_int(low: int, high: int, *, reason: str = ""):
    """An argparse ``type``: an integer in ``[low, high]``."""

    def parse(text: str) -> int:
        expected = f"an integer in [{low}, {high}]"
        if reason:
            expected += f" ({reason})"
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text}: expected {expected}")
        return value

    parse.__name__ = "integer"
    return parse
