"""A robust point to aim the CoM at: the centre of the largest disc inside the feasible CoM
polygon (its Chebyshev centre), found by one LP."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from ik.errors import IKSolverError
from stability import ConvexPolygon


@dataclass(frozen=True, eq=False)
class InteriorPoint:
    """Attributes: point, shape (2,) [m] in the polygon's coordinates; radius [m], the
    distance from ``point`` to the polygon's boundary (0 for a point or segment)."""

    point: np.ndarray
    radius: float


def chebyshev_centre(polygon: ConvexPolygon) -> InteriorPoint:
    """The point of ``polygon`` farthest from its boundary.

    Maximises r subject to n_i . x + r <= b_i for each edge (unit outward normal n_i, offset
    b_i). A polygon with fewer than 3 vertices (a segment or a point) gives its midpoint.
    """
    vertices = polygon.vertices
    if len(vertices) < 3:
        return InteriorPoint(vertices.mean(axis=0), 0.0)
    normals, offsets = polygon.normals, polygon.offsets
    A = np.hstack([normals, np.ones((len(normals), 1))])
    result = linprog(
        np.array([0.0, 0.0, -1.0]),
        A_ub=A,
        b_ub=offsets,
        bounds=[(None, None), (None, None), (0.0, None)],
        method="highs",
    )
    if result.status != 0:
        raise IKSolverError(f"Chebyshev centre LP failed on a {len(vertices)}-gon: "
                            f"{result.message}")
    return InteriorPoint(result.x[:2].copy(), float(result.x[2]))
