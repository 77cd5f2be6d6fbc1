"""How much of its friction a stance needs: the least friction scale at which ``lp`` holds.

``lp``'s strength ratio scales the force caps and never the friction: a stance at ratio 0.4
may still need every bit of its friction, and a controller that does not realise ``lp``'s
force distribution then slides. :func:`least_friction_scale` measures that margin: the least
factor ``s`` in [0, 1] such that the stance still holds (``lp`` strength ratio <= 1) with every
contact's friction coefficient times ``s``. Friction pyramids of a smaller coefficient lie
inside those of a larger one, so holding is monotone in ``s`` and bisection finds it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from stability.contact import Contact
from stability.errors import StabilityInputError
from stability.evaluate import evaluate
from stability.wrench import DEFAULT_GRAVITY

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
        com: Centre of mass in the world frame, shape (3,) [m].
        mass: Total mass [kg].
        effector_limits: Cap on each named effector's summed normal force [N] (as
            :func:`stability.evaluate`).
        gravity: Gravity vector [m/s^2].
        external_wrench: External (force [N], moment about the CoM [N m]), shape (6,).
        tolerance: Resolution of the answer, in (0, 0.1] [-].
        allow_unused_limits: As :func:`stability.evaluate`.

    Returns:
        ``s`` in [0, 1]: the stance holds with every ``mu`` times ``s`` and, unless ``s`` is
        0, not with every ``mu`` times ``s - tolerance``; ``inf`` when it does not hold even
        with the full friction.

    Raises:
        StabilityInputError: an input is invalid (the message names it).
    """
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) or not (
        0.0 < tolerance <= 0.1
    ):
        raise StabilityInputError.for_field("tolerance", tolerance, "a number in (0, 0.1] [-]")
    contacts = list(contacts)

    def holds(scale: float) -> bool:
        scaled = [Contact(c.position, c.normal, c.mu * scale, c.max_force, c.effector)
                  for c in contacts]
        verdict = evaluate(scaled, com, mass, method="lp", effector_limits=effector_limits,
                           gravity=gravity, external_wrench=external_wrench,
                           allow_unused_limits=allow_unused_limits)
        return verdict.strength_ratio <= 1.0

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
