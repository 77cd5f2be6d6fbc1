"""The registry of stability estimators, selectable by name.

Every method takes a :class:`ContactSet` and the wrench the contacts must apply (``-w_d``,
moments about the set's reference point) and returns a :class:`Support`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from stability.contact_set import ContactSet
from stability.errors import UnknownMethodError
from stability.gauge import SpanHull
from stability.lp import Support, solve_once
from stability.minkowski import DEFAULT_MAX_VERTICES, minkowski_hull
from stability.zmp import zmp_support


@dataclass(frozen=True)
class Method:
    """One estimator.

    Attributes:
        name: Registry key.
        summary: One line for ``--help`` and reports.
        solve: ``(contact_set, wrench, options) -> Support``.
        force_limited: Whether the method honours force limits at all.
    """

    name: str
    summary: str
    solve: Callable[[ContactSet, np.ndarray, dict], Support]
    force_limited: bool


def _lp(contact_set: ContactSet, wrench: np.ndarray, options: dict) -> Support:
    return solve_once(contact_set, wrench, load=options.get("load"))


def _cone(contact_set: ContactSet, wrench: np.ndarray, options: dict) -> Support:
    return solve_once(contact_set, wrench, capped=False, load=options.get("load"))


def _hull(contact_set: ContactSet, wrench: np.ndarray, options: dict) -> Support:
    generators = contact_set.edge_wrenches().reshape(-1, 6)
    return Support(SpanHull.build(generators).gauge(wrench), None)


def _minkowski(contact_set: ContactSet, wrench: np.ndarray, options: dict) -> Support:
    max_vertices = options.get("max_vertices", DEFAULT_MAX_VERTICES)
    return Support(minkowski_hull(contact_set, max_vertices).gauge(wrench), None)


METHODS: dict[str, Method] = {
    method.name: method
    for method in (
        Method("lp", "exact force-limited test (daqp, bounds checked; HiGHS near 1)", _lp, True),
        Method(
            "minkowski", "paper's fix: Minkowski sum of per-effector hulls", _minkowski, True
        ),
        Method("hull", "paper's estimator: convex hull of all contact wrenches", _hull, True),
        Method("cone", "unbounded polyhedral cone (no force limits)", _cone, False),
        Method("zmp", "zero moment point in the support polygon (flat ground only)", zmp_support,
               False),
    )
}


def get_method(name: str) -> Method:
    """The registered method called ``name``; an unknown name lists the valid ones."""
    try:
        return METHODS[name]
    except (KeyError, TypeError):
        raise UnknownMethodError(
            f"unknown stability method {name!r}; valid methods: {', '.join(METHODS)}"
        ) from None
