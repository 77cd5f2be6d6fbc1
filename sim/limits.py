"""Force limits scaled the way the paper's Table IV scales them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from scenes import FINGERS_SUFFIX
from stability import Contact


def scale_limits(
    contacts: Sequence[Contact],
    effector_limits: Mapping[str, float],
    *,
    finger: float = 1.0,
    foot: float = 1.0,
) -> tuple[list[Contact], dict[str, float]]:
    """Contacts and effector limits with the grip scaled by ``finger`` and the feet's caps by
    ``foot``.

    A hand's grip comes from its finger torque (Eq 7), so ``finger`` scales the finger
    effectors (``<hand>_fingers``: each phalanx contact and their total); palm contacts, the
    hand resting or pushing on its hold, keep their caps.
    """

    def factor(effector: str) -> float:
        if effector.endswith(FINGERS_SUFFIX):
            return finger
        return foot if effector.endswith("foot") else 1.0

    scaled = [
        Contact(c.position, c.normal, c.mu, c.max_force * factor(c.effector), c.effector)
        for c in contacts
    ]
    limits = {effector: cap * factor(effector) for effector, cap in effector_limits.items()}
    return scaled, limits
