"""Estimator predictions as the experiments record them."""

from __future__ import annotations

import math

from scenes import GRAVITY
from stability import TooManyVerticesError, evaluate


def strength_ratio(contacts, limits, com, mass, method: str, wrench=None) -> float:
    """``method``'s strength ratio under the scene's gravity and an optional external wrench
    (force [N], moment about the CoM [N m]); NaN when ``minkowski`` refuses its sum."""
    try:
        return evaluate(
            contacts,
            com,
            mass,
            method=method,
            effector_limits=limits,
            allow_unused_limits=True,
            gravity=(0.0, 0.0, -GRAVITY),
            external_wrench=wrench,
        ).strength_ratio
    except TooManyVerticesError:
        return math.nan


def ratio_json(ratio: float):
    """A strength ratio as JSON: a number, "inf" (unsupportable) or None (not evaluated)."""
    if math.isnan(ratio):
        return None
    return ratio if math.isfinite(ratio) else "inf"
