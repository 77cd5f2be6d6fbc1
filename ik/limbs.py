"""What kind of limb a limb name is: the one place in ``ik`` that reads it from the name.

The four limbs are fixed (:data:`scenes.LIMBS`): ``left_hand``, ``right_hand``, ``left_foot``
and ``right_foot``. When the scene gives limbs typed kinds, only this module changes.
"""

from __future__ import annotations

#: Lateral side of each limb: +1 on the robot's left, -1 on its right.
SIDE = {"left_hand": 1.0, "right_hand": -1.0, "left_foot": 1.0, "right_foot": -1.0}

HANDS = ("left_hand", "right_hand")
FEET = ("left_foot", "right_foot")


def is_hand(limb: str) -> bool:
    """True for ``left_hand`` and ``right_hand``."""
    return limb in HANDS


def is_foot(limb: str) -> bool:
    """True for ``left_foot`` and ``right_foot``."""
    return limb in FEET
