import numpy as np
import pytest

from stability import StabilityInputError, edge_directions, face_normals, tangent_basis
from stability.pyramid import check_edges


def test_tangent_basis_follows_the_documented_convention():
    normals = np.array([[0, 0, 1.0], [1.0, 0, 0], [0.6, 0.8, 0]])
    t1, t2 = tangent_basis(normals)
    # a = x unless |n_x| > 0.9, then a = y; t1 = normalize(n x a); t2 = n x t1.
    expected_t1 = np.array([[0, 1.0, 0], [0, 0, 1.0], [0, 0, -1.0]])
    np.testing.assert_allclose(t1, expected_t1, atol=1e-12)
    np.testing.assert_allclose(t2, np.cross(normals, t1), atol=1e-12)
    np.testing.assert_allclose(np.cross(t1, t2), normals, atol=1e-12)


@pytest.mark.parametrize("edges", [3, 4, 6, 8])
def test_edges_have_unit_normal_component_and_faces_point_inwards(edges):
    rng = np.random.default_rng(edges)
    normals = rng.normal(size=(5, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    mu = rng.uniform(0.1, 1.0, 5)
    directions = edge_directions(normals, mu, edges)
    faces = face_normals(normals, mu, edges)
    for i in range(5):
        np.testing.assert_allclose(directions[i] @ normals[i], 1.0)
        tangential = directions[i] - normals[i]
        np.testing.assert_allclose(np.linalg.norm(tangential, axis=1), mu[i])
        heights = faces[i] @ directions[i].T  # (faces, edges)
        assert np.all(heights > -1e-12)
        # Face j is spanned by edges j and j + 1.
        for j in range(edges):
            assert abs(heights[j, j]) < 1e-12
            assert abs(heights[j, (j + 1) % edges]) < 1e-12
        # The normal is strictly inside; a force just beyond an edge is outside.
        assert np.all(faces[i] @ normals[i] > 0)
        outside = directions[i][0] + 0.05 * (directions[i][0] - normals[i])
        assert np.min(faces[i] @ outside) < 0


@pytest.mark.parametrize("edges", [2, 0, 4.0, True, "4"])
def test_bad_edge_counts_are_rejected(edges):
    with pytest.raises(StabilityInputError, match="edges"):
        check_edges(edges)
