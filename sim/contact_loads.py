"""The contact loads force control commands: per limb, the wrench its contacts should carry.

For one waypoint of a plan, a distribution of the load over its contacts, in one of two ways
(``ReplaySettings.load_sharing``):

- ``"widest_floor"`` (default): the least-norm distribution
  (:func:`stability.distribution.distribute_forces`) among those that keep the widest edge
  floor on every supporting palm and sole (:func:`stability.distribution.widest_floor`): each
  of their contacts holds with the largest normal-force margin in newtons the stance allows,
  the same for all. A friction share is relative to the load a contact happens to carry: the
  least-friction distribution of a left-hand swing gave the left foot 5 % of the weight at 0.97
  of its friction, 2 N from sliding, and in physics that foot slid.
- ``"least_friction"``: the least-norm distribution with every ``mu`` scaled by the
  waypoint's friction need (the least share of every mu with which the contacts hold,
  :func:`stability.least_friction_scale`), so that no contact is asked for a larger share of
  its friction than the stance needs.

Either falls back to the least-norm distribution at the full friction, and else to nothing
(gravity compensation alone). The wrenches are summed per limb: the force on the robot [N]
and its moment about the world origin [N m], world axes. The fingers' contacts are not
floored: their caps are the grip's.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from scenes import GRAVITY
from stability import Contact, SolverError, least_friction_scale
from stability.distribution import distribute_forces, widest_floor
from stability.wrench import cross

logger = logging.getLogger(__name__)

#: The ways of sharing the load (``ReplaySettings.load_sharing``).
LOAD_SHARINGS = ("widest_floor", "least_friction")
#: Smallest friction share the least-friction distribution works within [-] (a stance that
#: needs no friction at all still gets a well-posed pyramid).
LEAST_SHARE = 1e-3
#: The floor kept is the widest less this share of the load (so that the least-norm problem
#: stays strictly feasible within daqp's tolerance) [-].
FLOOR_TOLERANCE = 1e-6
_GRAVITY = (0.0, 0.0, -GRAVITY)


def friction_need(contacts: Sequence[Contact], com, mass: float,
                  limits: Mapping[str, float]) -> float:
    """The least share of every mu with which ``contacts`` hold the robot of ``mass`` [kg]
    with its CoM at ``com`` [m] under gravity [-] (inf: not at all)."""
    return least_friction_scale(contacts, com, mass, effector_limits=limits, gravity=_GRAVITY,
                                allow_unused_limits=True)


def limb_loads(contacts: Sequence[Contact], com, mass: float, limits: Mapping[str, float],
               limb_of_effector: Mapping[str, str], *,
               sharing: str = "widest_floor") -> dict[str, np.ndarray]:
    """Per limb: the wrench, shape (6,), its ``contacts`` carry when they hold the robot of
    ``mass`` [kg] with its CoM at ``com`` [m] under gravity, shared as ``sharing`` says (see
    the module docstring); empty when no distribution holds.

    Args:
        contacts: The supporting contacts (their effectors keyed by ``limits``).
        com: Centre of mass, shape (3,) [m].
        mass: Robot mass [kg].
        limits: Effector -> force cap [N].
        limb_of_effector: Effector name -> its limb (a limb's palm or sole is named after it).
        sharing: One of :data:`LOAD_SHARINGS`.

    Raises:
        KeyError: naming a contact's effector that is not in ``limb_of_effector``.
        ValueError: ``sharing`` is not one of :data:`LOAD_SHARINGS`.
    """
    if sharing not in LOAD_SHARINGS:
        raise ValueError(f"sharing {sharing!r}: expected one of {', '.join(LOAD_SHARINGS)}")
    contacts = list(contacts)
    for contact in contacts:
        if contact.effector not in limb_of_effector:
            raise KeyError(contact.effector)
    com = np.asarray(com, dtype=float)
    found = None
    if sharing == "widest_floor":
        found = _at_widest_floor(contacts, com, mass, limits, limb_of_effector)
    else:
        need = friction_need(contacts, com, mass, limits)
        if math.isfinite(need):
            share = max(need, LEAST_SHARE)
            found = _least_norm([replace(c, mu=c.mu * share) for c in contacts], com, mass,
                                limits)
    if found is None:  # at the full friction
        found = _least_norm(contacts, com, mass, limits)
    if found is None:
        return {}
    loads: dict[str, np.ndarray] = {}
    for contact, force in zip(found.contacts, found.forces, strict=True):
        wrench = loads.setdefault(limb_of_effector[contact.effector], np.zeros(6))
        wrench[:3] += force
        wrench[3:] += cross(contact.position, force)
    return loads


def _at_widest_floor(contacts, com, mass, limits, limb_of_effector):
    """The least-norm distribution keeping the widest floor on every palm and sole, or None
    (no floor above zero, or a solver failure: the caller falls back)."""
    floored = sorted({c.effector for c in contacts
                      if limb_of_effector[c.effector] == c.effector})
    if not floored:
        return None
    try:
        floor = widest_floor(contacts, com, mass, floored, effector_limits=limits,
                             gravity=_GRAVITY, allow_unused_limits=True)
    except SolverError as error:
        logger.info("contact loads: %s", error)
        return None
    kept = None if floor is None else floor - FLOOR_TOLERANCE * mass * GRAVITY
    if kept is None or kept <= 0.0:
        return None
    return _least_norm(contacts, com, mass, limits, floors=dict.fromkeys(floored, kept))


def _least_norm(contacts, com, mass, limits, floors=None):
    try:
        return distribute_forces(contacts, com, mass, effector_limits=limits, gravity=_GRAVITY,
                                 allow_unused_limits=True, floors=floors)
    except SolverError as error:
        logger.info("contact loads: %s", error)
        return None
