"""Primitive shapes (box, cylinder, capsule, sphere): one description for coal, URDF and viewers.

Every shape is centred on its own frame; cylinders and capsules run along that frame's z axis.
A capsule's ``length`` is its cylindrical part, as in coal (``2 * halfLength``) and PyBullet's
URDF ``<capsule length=...>``: its total extent along z is ``length + 2 * radius``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import coal
import numpy as np

from scenes.errors import ScenesError
from scenes.validation import require

KINDS = ("box", "cylinder", "capsule", "sphere")


@dataclass(frozen=True)
class Shape:
    """A primitive solid.

    Attributes:
        kind: One of ``box``, ``cylinder``, ``capsule``, ``sphere``.
        size: Full extents (x, y, z) [m] for a box; unused (empty) otherwise.
        radius: Radius [m] of a cylinder, capsule or sphere.
        length: Length [m] of a cylinder, or of a capsule's cylindrical part.
    """

    kind: str
    size: tuple[float, float, float] = ()
    radius: float = 0.0
    length: float = 0.0

    def __post_init__(self) -> None:
        require(self.kind in KINDS, "Shape.kind", self.kind, f"one of {', '.join(KINDS)}")
        if self.kind == "box":
            size = tuple(float(s) for s in self.size)
            require(len(size) == 3 and all(s > 0 and math.isfinite(s) for s in size),
                    "Shape.size", self.size, "3 finite lengths > 0 [m] for a box")
            object.__setattr__(self, "size", size)
            return
        require(self.radius > 0 and math.isfinite(self.radius), "Shape.radius", self.radius,
                f"a finite number > 0 [m] for a {self.kind}")
        if self.kind == "cylinder":
            require(self.length > 0, "Shape.length", self.length,
                    "a number > 0 [m] for a cylinder")
        if self.kind == "capsule":
            require(self.length >= 0, "Shape.length", self.length,
                    "a number >= 0 [m] for a capsule")

    @staticmethod
    def box(size_x: float, size_y: float, size_z: float) -> Shape:
        return Shape("box", size=(size_x, size_y, size_z))

    @staticmethod
    def cylinder(radius: float, length: float) -> Shape:
        return Shape("cylinder", radius=radius, length=length)

    @staticmethod
    def capsule(radius: float, length: float) -> Shape:
        return Shape("capsule", radius=radius, length=length)

    @staticmethod
    def sphere(radius: float) -> Shape:
        return Shape("sphere", radius=radius)

    def volume(self) -> float:
        """Volume [m^3]."""
        if self.kind == "box":
            return self.size[0] * self.size[1] * self.size[2]
        r = self.radius
        if self.kind == "sphere":
            return 4.0 / 3.0 * math.pi * r**3
        cylinder = math.pi * r**2 * self.length
        if self.kind == "cylinder":
            return cylinder
        return cylinder + 4.0 / 3.0 * math.pi * r**3

    def inertia(self, mass: float) -> np.ndarray:
        """Rotational inertia of the solid with uniform density about its centre, shape (3, 3)
        [kg m^2]."""
        if self.kind == "box":
            x, y, z = self.size
            return mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
        r = self.radius
        if self.kind == "sphere":
            return np.eye(3) * 0.4 * mass * r * r
        h = self.length
        if self.kind == "cylinder":
            perp = mass * (3.0 * r * r + h * h) / 12.0
            return np.diag([perp, perp, 0.5 * mass * r * r])
        # capsule: cylinder plus two hemispheres, masses split by volume
        density = mass / self.volume()
        m_cyl = density * math.pi * r * r * h
        m_sph = density * 4.0 / 3.0 * math.pi * r**3  # both hemispheres together
        axial = 0.5 * m_cyl * r * r + 0.4 * m_sph * r * r
        offset = 0.5 * h + 3.0 * r / 8.0  # hemisphere centroid from the capsule centre
        perp = m_cyl * (3.0 * r * r + h * h) / 12.0 + m_sph * (83.0 / 320.0 * r * r + offset**2)
        return np.diag([perp, perp, axial])

    def half_extent_z(self) -> float:
        """Half the extent along the shape's z axis [m]."""
        if self.kind == "box":
            return 0.5 * self.size[2]
        if self.kind == "sphere":
            return self.radius
        if self.kind == "cylinder":
            return 0.5 * self.length
        return 0.5 * self.length + self.radius

    def to_coal(self) -> coal.CollisionGeometry:
        """A new coal collision geometry for this shape."""
        if self.kind == "box":
            return coal.Box(*self.size)
        if self.kind == "sphere":
            return coal.Sphere(self.radius)
        if self.kind == "cylinder":
            return coal.Cylinder(self.radius, self.length)
        return coal.Capsule(self.radius, self.length)

    @staticmethod
    def from_coal(geometry: coal.CollisionGeometry) -> Shape:
        """The shape of a coal primitive (Box, Cylinder, Capsule, Sphere)."""
        if isinstance(geometry, coal.Box):
            return Shape.box(*(2.0 * np.asarray(geometry.halfSide)).tolist())
        if isinstance(geometry, coal.Capsule):
            return Shape.capsule(geometry.radius, 2.0 * geometry.halfLength)
        if isinstance(geometry, coal.Cylinder):
            return Shape.cylinder(geometry.radius, 2.0 * geometry.halfLength)
        if isinstance(geometry, coal.Sphere):
            return Shape.sphere(geometry.radius)
        raise ScenesError(
            f"only box, cylinder, capsule and sphere geometry is supported, got "
            f"{type(geometry).__name__}"
        )

    def to_dict(self) -> dict:
        if self.kind == "box":
            return {"kind": "box", "size": list(self.size)}
        if self.kind == "sphere":
            return {"kind": "sphere", "radius": self.radius}
        return {"kind": self.kind, "radius": self.radius, "length": self.length}
