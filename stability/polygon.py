"""Convex polygons in a plane: support polygons and feasible CoM regions."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from stability.errors import StabilityInputError

#: Distance below which points count as coincident or collinear [m].
GEOMETRY_TOLERANCE = 1e-9


#: Points per block of :meth:`ConvexPolygon.contains` (two float columns fit in L2) [-].
_BLOCK = 16384

@dataclass(frozen=True, eq=False)
class ConvexPolygon:
    """A convex polygon given by its vertices in counter-clockwise order, shape (k, 2) [m].

    ``k`` may be 1 (a point) or 2 (a segment) for degenerate regions; then ``contains`` accepts
    only points within ``tolerance`` of them.
    """

    vertices: np.ndarray
    normals: np.ndarray = field(init=False, repr=False)
    offsets: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        vertices = np.array(self.vertices, dtype=float).reshape(-1, 2)
        if len(vertices) == 0:
            raise StabilityInputError.for_field("ConvexPolygon.vertices", [],
                                                "at least one vertex")
        vertices.setflags(write=False)
        object.__setattr__(self, "vertices", vertices)
        if len(vertices) >= 3:
            edges = np.roll(vertices, -1, axis=0) - vertices
            normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
            normals /= np.linalg.norm(normals, axis=1, keepdims=True)
            offsets = np.einsum("ij,ij->i", normals, vertices)
        else:
            normals, offsets = np.zeros((0, 2)), np.zeros(0)
        object.__setattr__(self, "normals", normals)
        object.__setattr__(self, "offsets", offsets)

    @classmethod
    def hull_of(cls, points: np.ndarray) -> ConvexPolygon:
        """The convex hull of planar points, shape (n, 2) [m]; degenerate sets give a segment
        or a point."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        span = points - points[0]
        if np.max(np.linalg.norm(span, axis=1)) <= GEOMETRY_TOLERANCE:
            return cls(points[:1])
        try:
            hull = ConvexHull(points)
        except QhullError:
            # Collinear: keep the two extreme points along the line.
            direction = span[np.argmax(np.linalg.norm(span, axis=1))]
            along = span @ direction
            return cls(points[[int(np.argmin(along)), int(np.argmax(along))]])
        return cls(points[hull.vertices])  # qhull lists 2D vertices counter-clockwise

    @property
    def area(self) -> float:
        """Enclosed area [m^2]."""
        if len(self.vertices) < 3:
            return 0.0
        x, y = self.vertices[:, 0], self.vertices[:, 1]
        return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance to the boundary, negative inside, shape (n,) [m]; for ``k >= 3``
        the largest half-plane violation (exact outside near edges, a lower bound near
        corners)."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        if len(self.vertices) >= 3:
            return np.max(points @ self.normals.T - self.offsets, axis=1)
        start = self.vertices[0]
        end = self.vertices[-1]
        segment = end - start
        length2 = float(segment @ segment)
        t = np.zeros(len(points)) if length2 == 0.0 else (points - start) @ segment / length2
        closest = start + np.clip(t, 0.0, 1.0)[:, None] * segment
        return np.linalg.norm(points - closest, axis=1)

    def contains(self, points: np.ndarray, tolerance: float = GEOMETRY_TOLERANCE) -> np.ndarray:
        """Whether each point, shape (n, 2) or (2,) [m], lies in the polygon (within
        ``tolerance`` [m]); returns a bool array of shape (n,).

        For ``k >= 3`` this tests the half-planes one edge at a time on blocks of points that
        fit in cache: the same answer as ``signed_distance(points) <= tolerance``, without the
        (n, k) matrix product, which is memory-bound for large batches.
        """
        points = np.atleast_2d(np.asarray(points, dtype=float))
        if len(self.vertices) < 3:
            return self.signed_distance(points) <= tolerance
        inside = np.empty(len(points), dtype=bool)
        bounds = self.offsets + tolerance
        for start in range(0, len(points), _BLOCK):
            x = points[start:start + _BLOCK, 0]
            y = points[start:start + _BLOCK, 1]
            block = np.ones(len(x), dtype=bool)
            for (nx, ny), bound in zip(self.normals.tolist(), bounds.tolist(), strict=True):
                block &= x * nx + y * ny <= bound
            inside[start:start + _BLOCK] = block
        return inside


@dataclass(frozen=True, eq=False)
class PlaneFrame:
    """A plane through ``origin`` with unit ``normal`` and in-plane axes ``axes`` (2, 3)."""

    origin: np.ndarray
    normal: np.ndarray
    axes: np.ndarray

    def project(self, points: np.ndarray) -> np.ndarray:
        """In-plane coordinates of 3D points, shape (n, 3) -> (n, 2) [m] (projected along the
        normal)."""
        points = np.atleast_2d(points)
        # Column by column: a (n, 3) @ (3, 2) product is memory-bound for large n.
        relative = [points[:, i] - self.origin[i] for i in range(3)]
        return np.column_stack([
            relative[0] * axis[0] + relative[1] * axis[1] + relative[2] * axis[2]
            for axis in self.axes.tolist()
        ])

    def lift(self, coordinates: np.ndarray) -> np.ndarray:
        """3D points of in-plane coordinates, shape (n, 2) -> (n, 3) [m]."""
        return self.origin + np.atleast_2d(coordinates) @ self.axes
