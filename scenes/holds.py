"""Holds: the things a limb can rest on (a rung or the ground)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenes.errors import ScenesError, StanceError
from scenes.validation import FieldError, require


def _read_only(name: str, value, shape=(3,)) -> np.ndarray:
    array = np.array(value, dtype=float)
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise FieldError(name, value, f"a finite array of shape {shape}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Rung:
    """A ladder rung: a cylinder between the rails.

    Attributes:
        index: Rung number, 1 for the lowest.
        name: World object name, ``rung_<index>``.
        centre: Axis midpoint in the world, shape (3,) [m].
        axis: Unit axis direction (+y for an untilted ladder), shape (3,).
        radius: [m].
        half_length: Half the clear length between the rails [m].
        mu: Friction coefficient [-].
    """

    index: int
    name: str
    centre: np.ndarray
    axis: np.ndarray
    radius: float
    half_length: float
    mu: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _read_only(f"{self.name}.centre", self.centre))
        axis = _read_only(f"{self.name}.axis", self.axis)
        length = float(np.linalg.norm(axis))
        require(length > 0.0, f"{self.name}.axis", axis.tolist(), "a non-zero direction")
        object.__setattr__(self, "axis", _read_only(f"{self.name}.axis", axis / length))
        require(self.radius > 0, f"{self.name}.radius", self.radius, "a number > 0 [m]")
        require(self.half_length > 0, f"{self.name}.half_length", self.half_length,
                "a number > 0 [m]")
        require(self.mu >= 0, f"{self.name}.mu", self.mu, "a number >= 0")

    def point(self, along: float = 0.0) -> np.ndarray:
        """Point on the axis ``along`` [m] from the centre (positive along ``axis``), shape (3,).

        Raises:
            StanceError: if ``|along|`` exceeds the clear half length.
        """
        if abs(along) > self.half_length:
            raise StanceError.for_field(
                "along", along, f"|along| <= {self.half_length} m on {self.name} (within its rails)"
            )
        return self.centre + along * self.axis

    def axial(self, point: np.ndarray) -> float:
        """Signed position of ``point``'s projection on the axis, from the centre [m]."""
        return float(np.dot(np.asarray(point) - self.centre, self.axis))

    def radial(self, point: np.ndarray) -> np.ndarray:
        """Unit vector from the axis toward ``point``, perpendicular to the axis, shape (3,)."""
        offset = np.asarray(point, dtype=float) - self.centre
        offset = offset - np.dot(offset, self.axis) * self.axis
        length = np.linalg.norm(offset)
        if length < 1e-12:
            raise ScenesError(
                f"point {np.asarray(point).tolist()} lies on rung {self.index}'s axis"
            )
        return offset / length

    def surface_distance(self, point: np.ndarray) -> float:
        """Signed distance from ``point`` to the rung's cylindrical surface [m]."""
        offset = np.asarray(point, dtype=float) - self.centre
        offset = offset - np.dot(offset, self.axis) * self.axis
        return float(np.linalg.norm(offset) - self.radius)

    def to_dict(self) -> dict:
        return {
            "kind": "rung",
            "index": self.index,
            "name": self.name,
            "centre": self.centre.tolist(),
            "axis": self.axis.tolist(),
            "radius": self.radius,
            "half_length": self.half_length,
            "mu": self.mu,
        }


@dataclass(frozen=True, eq=False)
class Ground:
    """The ground plane z = ``height`` with upward normal. Attributes: height [m], mu [-]."""

    name: str = "ground"
    height: float = 0.0
    mu: float = 0.4

    @property
    def normal(self) -> np.ndarray:
        return np.array([0.0, 0.0, 1.0])

    def surface_distance(self, point: np.ndarray) -> float:
        """Signed height of ``point`` above the ground [m]."""
        return float(np.asarray(point)[2] - self.height)

    def to_dict(self) -> dict:
        return {"kind": "ground", "name": self.name, "height": self.height, "mu": self.mu}
