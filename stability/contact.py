"""A point contact between the robot and its environment, with a force limit."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stability.errors import StabilityInputError
from stability.validation import friction_coefficient, point, positive, require, vector


@dataclass(frozen=True, eq=False)
class Contact:
    """One point contact with a Coulomb friction cone and a cap on its normal force.

    Attributes:
        position: Contact point in the world frame, shape (3,) [m].
        normal: Direction of the force the environment applies to the robot, shape (3,);
            normalised on construction (a unit vector afterwards).
        mu: Coulomb friction coefficient [-], >= 0.
        max_force: Cap on the normal component of this contact's force [N], finite and > 0.
        effector: Name of the end effector the contact belongs to ("left_hand", ...).

    Arrays are stored read-only. Contacts compare by identity (they hold arrays).
    """

    position: np.ndarray
    normal: np.ndarray
    mu: float
    max_force: float
    effector: str

    def __post_init__(self) -> None:
        position = point("Contact.position", self.position)
        normal = vector("Contact.normal", self.normal)
        length = float(np.linalg.norm(normal))
        if length < 1e-9:
            raise StabilityInputError.for_field("Contact.normal", normal.tolist(),
                                                "a non-zero vector")
        normal = normal / length
        normal.setflags(write=False)
        require(isinstance(self.effector, str) and bool(self.effector), "Contact.effector",
                self.effector, "a non-empty string")
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "normal", normal)
        object.__setattr__(self, "mu", friction_coefficient("Contact.mu", self.mu))
        object.__setattr__(self, "max_force", positive("Contact.max_force", self.max_force))

    def to_dict(self) -> dict:
        """The contact as plain JSON-ready data (the ``rung check`` schema)."""
        return {
            "position": self.position.tolist(),
            "normal": self.normal.tolist(),
            "mu": self.mu,
            "max_force": self.max_force,
            "effector": self.effector,
        }
