"""ConvexPolygon and PlaneFrame against independent computations."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.path import Path

from stability import ConvexPolygon, PlaneFrame


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_contains_agrees_with_an_independent_point_in_polygon_test(seed):
    rng = np.random.default_rng(seed)
    polygon = ConvexPolygon.hull_of(rng.normal(size=(12, 2)))
    # more points than one block, many of them near the boundary
    points = np.vstack([rng.uniform(-3, 3, size=(40_000, 2)),
                        polygon.vertices + rng.normal(scale=1e-6, size=polygon.vertices.shape)])
    expected = Path(polygon.vertices).contains_points(points, radius=0.0)
    got = polygon.contains(points)
    distance = polygon.signed_distance(points)
    clear = np.abs(distance) > 1e-6  # matplotlib's own edge handling differs within rounding
    assert np.array_equal(got[clear], expected[clear])
    assert np.array_equal(got, distance <= 1e-9)


def test_contains_of_a_segment_and_a_point():
    segment = ConvexPolygon.hull_of(np.array([[0.0, 0.0], [1.0, 0.0]]))
    assert segment.contains(np.array([[0.5, 0.0], [0.5, 0.1], [1.5, 0.0]])).tolist() == [
        True, False, False]


def test_project_matches_the_dot_products():
    rng = np.random.default_rng(3)
    axes = np.linalg.qr(rng.normal(size=(3, 3)))[0][:, :2].T
    frame = PlaneFrame(origin=rng.normal(size=3), normal=np.cross(axes[0], axes[1]), axes=axes)
    points = rng.normal(size=(1000, 3))
    expected = np.array([[(p - frame.origin) @ a for a in axes] for p in points])
    assert np.allclose(frame.project(points), expected, atol=1e-12)
    assert np.allclose(frame.project(frame.lift(expected)), expected, atol=1e-12)
