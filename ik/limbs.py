"""What kind of limb a limb is, for ``ik``: hands and feet from :data:`scenes.HANDS` and
:data:`scenes.FEET` (the scene's typed effectors use the same tuples), and each limb's side.
The only module of ``ik`` that knows the limbs by name.
"""

from __future__ import annotations

from scenes import FEET, HANDS

#: Lateral side of each limb: +1 on the robot's left, -1 on its right.
SIDE = {"left_hand": 1.0, "right_hand": -1.0, "left_foot": 1.0, "right_foot": -1.0}

__all__ = ["FEET", "HANDS", "SIDE", "is_foot", "is_hand"]


def is_hand(limb: str) -> bool:
    """True for ``left_hand`` and ``right_hand``."""
    return limb in HANDS


def is_foot(limb: str) -> bool:
    """True for ``left_foot`` and ``right_foot``."""
    return limb in FEET
