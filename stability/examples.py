"""Synthetic stances for tests, benchmarks and the demo: a robot on a vertical ladder.

The ladder's rungs run along world y in the plane x = 0; the robot hangs on the -x side. Feet
stand on top of a rung (normals up), hands hook a higher rung with finger contacts around its
far side (normals point radially out of the rung, towards +x, from 45 deg above the axis to
30 deg below it), so the hands pull the robot towards the ladder. This is the paper's planar
grip model (Eq 5) made three-dimensional.
"""

from __future__ import annotations

import numpy as np

from stability.contact import Contact
from stability.validation import positive, whole
from stability.wrench import STANDARD_GRAVITY

#: Standard gravity [m/s^2] (:data:`stability.STANDARD_GRAVITY`).
G = STANDARD_GRAVITY


def ladder_stance(
    contacts_per_limb: int = 1,
    *,
    hand_contacts: int | None = None,
    mass: float = 48.0,
    hand_height: float = 1.0,
    rung_radius: float = 0.02,
    hand_spacing: float = 0.3,
    foot_spacing: float = 0.24,
    mu: float = 0.4,
    hand_limit: float = 1000.0,
    foot_limit: float | None = None,
    limbs: tuple[str, ...] = ("left_hand", "right_hand", "left_foot", "right_foot"),
) -> list[Contact]:
    """Contacts of a ladder stance: feet on the rung at z = 0, hands on the rung at
    ``hand_height`` [m].

    Args:
        contacts_per_limb: Point contacts per limb (>= 1): spread along the rung for feet, and
            around the far side of the rung for hands.
        hand_contacts: Point contacts per hand, when it differs from ``contacts_per_limb``.
        mass: Robot mass [kg]; the default foot cap is ``2 m g`` as in the paper's code.
        hand_height: Height of the hand rung above the foot rung [m].
        rung_radius: Rung radius [m].
        hand_spacing: Distance between the hands along the rung [m].
        foot_spacing: Distance between the feet along the rung [m].
        mu: Friction coefficient of every contact.
        hand_limit: Cap on each hand contact's normal force [N].
        foot_limit: Cap on each foot contact's normal force [N]; default ``2 m g``.
        limbs: Which limbs are in contact (drop one for a three-point stance).
    """
    k_foot = whole("contacts_per_limb", contacts_per_limb, minimum=1)
    k_hand = k_foot if hand_contacts is None else whole("hand_contacts", hand_contacts, minimum=1)
    mass = positive("mass", mass)
    foot_cap = 2.0 * mass * G if foot_limit is None else positive("foot_limit", foot_limit)
    contacts = []
    for limb in limbs:
        side = 1.0 if limb.startswith("left") else -1.0
        if limb.endswith("foot"):
            offsets = np.linspace(-0.05, 0.05, k_foot) if k_foot > 1 else np.zeros(1)
            for dy in offsets:
                position = [0.0, side * foot_spacing / 2 + dy, rung_radius]
                contacts.append(Contact(position, [0.0, 0.0, 1.0], mu, foot_cap, limb))
        else:
            # On the far side of the rung, from 45 deg above its axis to 30 deg below it.
            angles = np.radians(np.linspace(45.0, -30.0, k_hand)) if k_hand > 1 else np.zeros(1)
            for angle in angles:
                normal = np.array([np.cos(angle), 0.0, np.sin(angle)])
                position = np.array([0.0, side * hand_spacing / 2, hand_height])
                contacts.append(
                    Contact(position + rung_radius * normal, normal, mu, hand_limit, limb)
                )
    return contacts
