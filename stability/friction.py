"""How much of its friction a stance needs: the least friction scale at which ``lp`` holds.

``lp``'s strength ratio scales the force caps and never the friction: a stance at ratio 0.4
may still need every bit of its friction, and a controller that does not realise ``lp``'s
force distribution then slides. :func:`least_friction_scale` measures that margin: the least
factor ``s`` in [0, 1] such that the stance still holds (``lp`` strength ratio <= 1) with every
contact's friction coefficient times ``s``. Friction pyramids of a smaller coefficient lie
inside those of a larger one, so holding is monotone in ``s`` and bisection finds it.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence

import numpy as np

from stability.contact import Contact
from stability.contact_set import ContactSet
from stability.errors import SolverError, StabilityInputError
from stability.lp import ForceLimitedProblem
from stability.validation import robot_mass
from stability.wrench import DEFAULT_GRAVITY, disturbance_wrench, gravity_values

logger = logging.getLogger(__name__)

#: Default resolution of the bisection on the friction scale [-].
FRICTION_TOLERANCE = 1e-3


def least_friction_scale(
    contacts: Sequence[Contact],
    com,
    mass: float,
    *,
    effector_limits: Mapping[str, float] | None = None,
    gravity=DEFAULT_GRAVITY,
    external_wrench=None,
    tolerance: float = FRICTION_TOLERANCE,
    allow_unused_limits: bool = False,
) -> float:
    """The least share of its friction the stance needs [-].

    Args:
        contacts: The stance's contacts.
        com: Centre of mass in the world frame, shape (3,), or several, shape (k, 3) [m]:
            then the share with which the stance holds every one of them (a path's worst).
        mass: Total mass [kg].
        effector_limits: Cap on each named effector's summed normal force [N] (as
            :func:`stability.evaluate`).
        gravity: Gravity vector [m/s^2].
        external_wrench: External (force [N], moment about the CoM [N m]), shape (6,).
        tolerance: Resolution of the answer, in (0, 0.1] [-].
        allow_unused_limits: As :func:`stability.evaluate`.

    Returns:
        ``s`` in [0, 1]: the stance holds (``lp`` strength ratio <= 1) with every ``mu``
        times ``s`` and, unless ``s`` is 0, not with every ``mu`` times ``s - tolerance``;
        ``inf`` when it does not hold even with the full friction. A scale below 1 at which
        the LP solver fails (with almost no friction the LP can be degenerate) counts as not
        holding: the answer then still holds, and may be up to ``tolerance`` high.

    Raises:
        StabilityInputError: an input is invalid (the message names it).
    """
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not (
        0.0 < tolerance <= 0.1
    ):
        raise StabilityInputError.for_field("tolerance", tolerance, "a number in (0, 0.1] [-]")
    contacts = list(contacts)
    coms = np.asarray(com, dtype=float)
    if coms.ndim == 1:
        coms = coms[None, :]
    if coms.ndim != 2 or coms.shape[1] != 3 or not len(coms):
        raise StabilityInputError.for_field("com", np.shape(com), "shape (3,) or (k, 3) [m]")
    mass = robot_mass("mass", mass)
    # the contact set is built once for its reference point and checks; each scale only
    # changes the friction coefficients
    base = ContactSet.build(contacts, effector_limits, allow_unused_limits=allow_unused_limits)
    wrenches = np.array([-disturbance_wrench(c, mass, reference=base.reference,
                                             gravity=gravity, external_wrench=external_wrench)
                         for c in coms])
    g = gravity_values(gravity)
    weight = mass * math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])
    load = max(float(np.max(np.linalg.norm(wrenches[:, :3], axis=1))), weight)

    def holds(scale: float) -> bool:
        scaled = ContactSet.build(
            [Contact(c.position, c.normal, c.mu * scale, c.max_force, c.effector)
             for c in contacts], effector_limits, allow_unused_limits=allow_unused_limits)
        problem = ForceLimitedProblem(scaled, load=load if load > 0.0 else None)
        try:
            return all(answer.strength_ratio <= 1.0 for answer in problem.solve_many(wrenches))
        except SolverError as error:
            if scale >= 1.0:
                raise
            # with (almost) no friction the pyramids collapse onto their normals and the LP
            # can be too degenerate for HiGHS: counted as not holding, which can only raise
            # the answer (the scale that is returned always holds)
            logger.debug("least_friction_scale: the LP at %g of mu failed (%s); counted as "
                         "not holding", scale, error)
            return False

    if not holds(1.0):
        return math.inf
    if holds(0.0):
        return 0.0
    low, high = 0.0, 1.0  # fails at low, holds at high
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        if holds(middle):
            high = middle
        else:
            low = middle
    return high
