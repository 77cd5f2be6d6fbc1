"""``evaluate``: the one entry point other planners call."""

from __future__ import annotations

import math
import operator
import threading
import time
from collections.abc import Mapping, Sequence

import numpy as np

from stability.contact import Contact
from stability.contact_set import ContactSet
from stability.lp import Support
from stability.methods import get_method
from stability.minkowski import DEFAULT_MAX_VERTICES
from stability.validation import point, robot_mass
from stability.verdict import Verdict
from stability.wrench import DEFAULT_GRAVITY, disturbance_values, edge_wrenches, gravity_values


def evaluate(
    contacts: Sequence[Contact],
    com,
    mass: float,
    method: str = "lp",
    effector_limits: Mapping[str, float] | None = None,
    edges: int = 4,
    gravity=DEFAULT_GRAVITY,
    com_acceleration=None,
    angular_momentum_rate=None,
    external_wrench=None,
    *,
    max_vertices: int = DEFAULT_MAX_VERTICES,
    allow_unused_limits: bool = False,
) -> Verdict:
    """Decide whether ``contacts`` can support the robot's load.

    Args:
        contacts: The stance's contacts.
        com: Centre of mass in the world frame, shape (3,) [m].
        mass: Total mass [kg].
        method: Estimator name, one of :data:`stability.METHODS` ("lp", "minkowski", "hull",
            "cone", "zmp").
        effector_limits: Cap on each named effector's summed normal force [N]. Every name
            must be the effector of some contact (a misspelt name raises
            :class:`UnknownEffectorError` with a suggestion) unless ``allow_unused_limits``.
        edges: Sides of each friction pyramid (>= 3); see :mod:`stability.pyramid`.
        gravity: Gravity vector [m/s^2].
        com_acceleration: CoM acceleration [m/s^2]; None for a static pose.
        angular_momentum_rate: Rate of angular momentum about the CoM [N m].
        external_wrench: External (force [N], moment about the CoM [N m]), shape (6,).
        max_vertices: Budget of the ``minkowski`` method's explicit sum.
        allow_unused_limits: Accept (and ignore) limits of effectors without contacts: for a
            planner that passes one limit table for every stance.

    Returns:
        The :class:`Verdict`; ``strength_ratio`` scales with the load, so doubling ``mass``
        and every limit together leaves it unchanged.

    Raises:
        StabilityInputError: an input is invalid (the message names it).
        UnknownMethodError: ``method`` is not registered.
        UnknownEffectorError: ``effector_limits`` names an effector no contact belongs to.
        TooManyVerticesError: ``minkowski`` would exceed ``max_vertices``.
    """
    chosen = get_method(method)
    contact_set = _LAST.contact_set(contacts, effector_limits, edges, allow_unused_limits)
    com = point("com", com)
    mass = robot_mass("mass", mass)
    g = gravity_values(gravity)
    values = disturbance_values(
        com, mass, contact_set.reference, g,
        com_acceleration, angular_momentum_rate, external_wrench,
    )
    wrench = np.array([-value for value in values])  # what the contacts must apply
    # The load scale of the lp and cone rows: the weight, or the whole force when larger.
    fx, fy, fz = values[:3]
    weight = mass * math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])
    load = max(math.sqrt(fx * fx + fy * fy + fz * fz), weight)
    options = {"max_vertices": max_vertices, "load": load if load > 0.0 else None}
    start = time.perf_counter()
    support = chosen.solve(contact_set, wrench, options)
    elapsed = time.perf_counter() - start
    return verdict_of(support, chosen.name, contact_set, wrench, elapsed)


class _LastContactSet(threading.local):
    """Per thread, the contact set of the last call, returned again for the same
    :class:`Contact` objects (contacts are immutable) with equal limits and pyramid: a planner
    checking many states of one stance passes the same contacts every time."""

    def __init__(self) -> None:
        self.key: tuple | None = None
        self.value: ContactSet | None = None

    def contact_set(self, contacts, effector_limits, edges, allow_unused: bool) -> ContactSet:
        if self._same(contacts, effector_limits, edges, allow_unused):
            return self.value
        contact_set = ContactSet.build(contacts, effector_limits, edges,
                                       allow_unused_limits=allow_unused)
        limits = None if effector_limits is None else dict(effector_limits)
        self.key = (contact_set.contacts, limits, (type(edges), edges, allow_unused))
        self.value = contact_set
        return contact_set

    def _same(self, contacts, effector_limits, edges, allow_unused: bool) -> bool:
        key = self.key
        if not (key is not None and isinstance(contacts, (list, tuple))
                and len(contacts) == len(key[0]) and all(map(operator.is_, contacts, key[0]))):
            return False
        try:
            return ((type(edges), edges, allow_unused) == key[2]
                    and (effector_limits is None if key[1] is None
                         else isinstance(effector_limits, Mapping)
                         and dict(effector_limits) == key[1]))
        except (TypeError, ValueError):  # values that do not compare (arrays): build anew,
            return False  # which names what is wrong with them


_LAST = _LastContactSet()


def verdict_of(
    support: Support, method: str, contact_set: ContactSet, wrench: np.ndarray, elapsed: float
) -> Verdict:
    """Wrap a method's :class:`Support` into a :class:`Verdict`, measuring the residual."""
    residual = 0.0
    if support.residual is not None:
        residual = support.residual
    elif support.forces is not None:
        applied = edge_wrenches(
            contact_set.positions, support.forces[:, None, :], contact_set.reference
        ).sum(axis=(0, 1))
        residual = float(np.max(np.abs(applied - wrench)))
    return Verdict(
        stable=support.strength_ratio <= 1.0,
        strength_ratio=support.strength_ratio,
        method=method,
        forces=support.forces,
        residual=residual,
        exact=support.exact,
        solve_time=elapsed,
    )
