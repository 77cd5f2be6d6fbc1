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


def area_centroid(vertices: np.ndarray) -> np.ndarray:
    """Centroid of the area of a counter-clockwise polygon, shape (2,) [m]."""
    x, y = vertices[:, 0], vertices[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = 0.5 * cross.sum()
    return np.array([((x + np.roll(x, -1)) * cross).sum(),
                     ((y + np.roll(y, -1)) * cross).sum()]) / (6.0 * area)


def chebyshev_centre(polygon: ConvexPolygon) -> InteriorPoint:
    """The point of ``polygon`` farthest from its boundary.

    Maximises r subject to n_i . x + r <= b_i for each edge (unit outward normal n_i, offset
    b_i). Elongated polygons have a whole segment of such centres; of those, the one closest
    (in the 1-norm) to the area centroid is returned, so symmetric stances get symmetric
    targets. A polygon with fewer than 3 vertices (a segment or a point) gives its midpoint.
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
    radius = float(result.x[2]) * (1.0 - 1e-9)
    centroid = area_centroid(vertices)
    # Second LP over (x, y, tx, ty): min tx + ty, |p - centroid| <= t, distance >= radius.
    rows = [np.hstack([normals, np.zeros((len(normals), 2))])]
    bounds_ub = [offsets - radius]
    for sign in (1.0, -1.0):
        rows.append(np.hstack([sign * np.eye(2), -np.eye(2)]))
        bounds_ub.append(sign * centroid)
    second = linprog(
        np.array([0.0, 0.0, 1.0, 1.0]),
        A_ub=np.vstack(rows),
        b_ub=np.concatenate(bounds_ub),
        bounds=[(None, None)] * 2 + [(0.0, None)] * 2,
        method="highs",
    )
    point = second.x[:2].copy() if second.status == 0 else result.x[:2].copy()
    return InteriorPoint(point, float(result.x[2]))
