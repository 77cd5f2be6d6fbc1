"""Minkowski-sum sizes (paper Eq 8, Table V) against sums actually built."""

from itertools import product

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from stability import (
    ContactSet,
    StabilityInputError,
    cumulative_minkowski_counts,
    minkowski_hull,
    minkowski_point_bound,
    minkowski_vertex_count,
)
from stability.examples import ladder_stance


def test_paper_counts():
    """Eq 8 as the paper prints it: 191 for 4 contacts with 4 edges, 15 with mu = 0."""
    assert minkowski_vertex_count(4, 4) == 191
    assert minkowski_vertex_count(4, 1) == 15


def sum_points(generators: list[np.ndarray]) -> np.ndarray:
    """Every point of sum_i {0, g_i1 .. g_ir}: one choice (or none) per contact."""
    points = []
    for choice in product(*[range(len(g) + 1) for g in generators]):
        point = np.zeros(generators[0].shape[1])
        for g, j in zip(generators, choice, strict=True):
            if j:
                point += g[j - 1]
        points.append(point)
    return np.array(points)


@pytest.mark.parametrize(("n", "r", "dimension"), [(2, 3, 3), (3, 2, 4), (3, 3, 3), (2, 4, 5)])
def test_actual_sums_reach_the_bound_not_eq8(n, r, dimension):
    """Random generic generators: the sum has exactly (r+1)^n - 1 distinct non-zero points,
    its hull never more vertices than that, and Eq 8 is below the point count."""
    rng = np.random.default_rng(n * 10 + r)
    generators = [rng.normal(size=(r, dimension)) for _ in range(n)]
    points = sum_points(generators)
    distinct = len(np.unique(np.round(points, 9), axis=0)) - 1
    assert distinct == minkowski_point_bound(n, r)
    vertices = len(ConvexHull(points).vertices)
    assert vertices <= minkowski_point_bound(n, r) + 1  # the origin may be a vertex
    assert minkowski_vertex_count(n, r) < distinct


def test_rung_four_contact_sum_exceeds_eq8():
    """rung's own four-contact ladder stance: 384 hull vertices, above Eq 8's 191 and below
    the bound's 624 (issue 8)."""
    contact_set = ContactSet.build(ladder_stance(1, mass=48.0, hand_limit=120.0))
    vertices = len(minkowski_hull(contact_set).vertices())
    assert minkowski_vertex_count(4, 4) < vertices <= minkowski_point_bound(4, 4) + 1
    assert vertices == 384


def test_frictionless_bound_agrees_with_eq8():
    """One generator per contact (mu = 0): the bound 2^n - 1 and Eq 8 count the same
    points (every non-empty subset of contacts)."""
    for n in range(1, 7):
        assert minkowski_point_bound(n, 1) == minkowski_vertex_count(n, 1) == 2**n - 1


def test_table_v_cumulative_column():
    generators = [16, 16, 8, 8] + [1] * 12
    expected = [
        16, 288, 2600, 23408, 46817, 93635, 187271, 374543, 749087, 1498175, 2996351,
        5992703, 11985407, 23970815, 47941631, 95883263,
    ]
    assert cumulative_minkowski_counts(generators) == expected


def test_cumulative_counts_match_a_built_sum():
    rng = np.random.default_rng(2)
    counts = [3, 2, 4]
    generators = [rng.normal(size=(k, 6)) for k in counts]
    for j in range(1, len(counts) + 1):
        points = sum_points(generators[:j])
        distinct = len(np.unique(np.round(points, 9), axis=0)) - 1
        assert cumulative_minkowski_counts(counts)[j - 1] == distinct


def test_bad_counts():
    with pytest.raises(StabilityInputError, match="n_contacts"):
        minkowski_vertex_count(0, 4)
    with pytest.raises(StabilityInputError, match="edges"):
        minkowski_point_bound(3, 0)
    with pytest.raises(StabilityInputError, match=r"generators\[1\]"):
        cumulative_minkowski_counts([4, 2.5])
