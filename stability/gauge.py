"""Gauges and vertices of convex hulls that contain the origin, in any dimension.

The paper's estimators test ``-w_d`` against a convex hull of wrenches by its facet hyperplanes
(Eq 6). Generator sets are often lower-dimensional (coplanar feet, a single contact), where
qhull refuses to work in 6D; these helpers first project onto the generators' linear span.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from stability.errors import StabilityError

logger = logging.getLogger(__name__)

#: Relative tolerance for the span's rank and for facets through the origin.
RANK_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class SpanHull:
    """``conv({0} U points)`` expressed in an orthonormal basis of the points' span.

    Attributes:
        basis: Orthonormal rows spanning the points, shape (r, d).
        points: The generators with the origin first, in span coordinates, shape (k + 1, r).
        equations: Facet hyperplanes ``normal . y + offset <= 0``, shape (m, r + 1); None when
            ``r <= 1``.
        vertex_indices: Indices into ``points`` of the hull's vertices.
        scale: Largest generator norm, for tolerances.
    """

    basis: np.ndarray
    points: np.ndarray
    equations: np.ndarray | None
    vertex_indices: np.ndarray
    scale: float

    @classmethod
    def build(cls, generators: np.ndarray) -> SpanHull:
        """Hull of the origin and ``generators`` (shape (k, d))."""
        generators = np.asarray(generators, dtype=float)
        dimension = generators.shape[1]
        scale = float(np.max(np.linalg.norm(generators, axis=1), initial=0.0))
        if scale == 0.0:
            return cls(np.zeros((0, dimension)), np.zeros((1, 0)), None, np.array([0]), 0.0)
        _, singular, vt = np.linalg.svd(generators, full_matrices=False)
        rank = int(np.sum(singular > RANK_TOLERANCE * singular[0]))
        basis = vt[:rank]
        points = np.vstack([np.zeros((1, rank)), generators @ basis.T])
        if rank == 1:
            coordinate = points[:, 0]
            ends = np.unique([int(np.argmin(coordinate)), int(np.argmax(coordinate))])
            return cls(basis, points, None, ends, scale)
        try:
            hull = ConvexHull(points)
        except QhullError:
            # Nearly degenerate sets (many contacts on one rung) can defeat qhull's exact
            # arithmetic; joggling the input by ~1e-11 relative is qhull's own remedy.
            logger.debug("qhull failed on %d points in %dD; retrying joggled", len(points), rank)
            try:
                hull = ConvexHull(points, qhull_options="QJ")
            except QhullError as error:
                raise StabilityError(
                    f"qhull failed on {len(points)} points spanning {rank} dimensions: {error}"
                ) from error
        return cls(basis, points, hull.equations, hull.vertices, scale)

    def gauge(self, target: np.ndarray) -> float:
        """Least ``t >= 0`` with ``target`` in ``t * hull``; ``inf`` when there is none."""
        target = np.asarray(target, dtype=float)
        size = float(np.linalg.norm(target))
        if self.scale == 0.0:
            return 0.0 if size == 0.0 else float("inf")
        inside = self.basis @ target
        if np.linalg.norm(target - self.basis.T @ inside) > RANK_TOLERANCE * max(size, self.scale):
            return float("inf")
        if self.equations is None:
            coordinate = self.points[:, 0]
            if inside[0] > 0.0:
                top = coordinate.max()
                return float(inside[0] / top) if top > 0.0 else float("inf")
            if inside[0] < 0.0:
                bottom = coordinate.min()
                return float(inside[0] / bottom) if bottom < 0.0 else float("inf")
            return 0.0
        normals = self.equations[:, :-1]
        offsets = self.equations[:, -1]
        heights = normals @ inside
        through_origin = offsets > -RANK_TOLERANCE * self.scale
        if np.any(heights[through_origin] > RANK_TOLERANCE * max(size, self.scale)):
            return float("inf")
        ratios = heights[~through_origin] / -offsets[~through_origin]
        return max(float(np.max(ratios, initial=0.0)), 0.0)

    def vertices(self) -> np.ndarray:
        """The hull's vertices in the original coordinates, shape (v, d)."""
        return self.points[self.vertex_indices] @ self.basis
