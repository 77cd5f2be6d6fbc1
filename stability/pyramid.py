"""Linearised friction cones: the ``edges``-sided pyramid of each contact.

Convention (stable across releases; other planners rely on it). For a contact with unit normal
``n`` and friction coefficient ``mu``:

- ``a = (1, 0, 0)`` unless ``|n_x| > 0.9``, then ``a = (0, 1, 0)``;
- ``t1 = normalize(n x a)``, ``t2 = n x t1`` (so ``t1 x t2 = n``);
- ``b_j = cos(2 pi j / r) t1 + sin(2 pi j / r) t2`` for ``j = 0 .. r-1``;
- edge ``j`` of the pyramid is ``n + mu b_j``; at the contact's force limit the edge force is
  ``max_force (n + mu b_j)`` [N], whose normal component is exactly ``max_force``.

The pyramid is inscribed in the friction cone, so it never claims more friction than ``mu``.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from stability.errors import StabilityInputError
from stability.wrench import cross

#: Smallest number of pyramid sides that encloses a volume.
MIN_EDGES = 3

#: Most pyramid sides: 64 sides follow the friction cone within 0.2 % (cos(pi / 64)), and the
#: problem grows with every side.
MAX_EDGES = 64


def check_edges(edges) -> int:
    """Return ``edges`` as an int in [3, 64], or raise :class:`StabilityInputError`."""
    if (
        isinstance(edges, bool)
        or not isinstance(edges, (int, np.integer))
        or not MIN_EDGES <= edges <= MAX_EDGES
    ):
        raise StabilityInputError.for_field(
            "edges",
            edges,
            f"an integer in [{MIN_EDGES}, {MAX_EDGES}] (sides of the friction pyramid; "
            f"{MAX_EDGES} follow the cone within 0.2 %)",
        )
    return int(edges)


def tangent_basis(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangent vectors ``t1, t2`` for unit normals of shape (n, 3); each result is (n, 3)."""
    normals = np.asarray(normals, dtype=float).reshape(-1, 3)
    helper = np.zeros_like(normals)
    use_y = np.abs(normals[:, 0]) > 0.9
    helper[~use_y, 0] = 1.0
    helper[use_y, 1] = 1.0
    t1 = cross(normals, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = cross(normals, t1)
    return t1, t2


#: Up to this many contacts, :func:`scaled_frames` works on Python floats: one numpy call
#: costs about as much as twenty float operations, and a frame needs about twenty.
_FLOAT_FRAMES = 24
#: The helper axes ``a`` (x, y) and the matrices with ``n @ _CROSS[a] = n x a``.
_HELPERS = np.eye(3)[:2]
_CROSS = np.zeros((2, 3, 3))
_CROSS[0, 2, 1], _CROSS[0, 1, 2] = 1.0, -1.0  # n x (1, 0, 0) = (0, z, -y)
_CROSS[1, 2, 0], _CROSS[1, 0, 2] = -1.0, 1.0  # n x (0, 1, 0) = (-z, 0, x)


def scaled_frames(normals: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Each contact's frame with its tangents scaled by friction: rows ``n, mu t1, mu t2``,
    shape (n, 3, 3), for unit normals.

    Edge ``j`` of the pyramid is ``(1, cos(2 pi j / r), sin(2 pi j / r)) @ frame``
    (:func:`edge_circle`). With ``s = |n x a| = sqrt(1 - (n . a)^2)``, ``t1 = n x a / s`` and
    ``t2 = n x t1 = (n (n . a) - a) / s``.
    """
    normals = np.asarray(normals, dtype=float).reshape(-1, 3)
    mu = np.asarray(mu, dtype=float).reshape(-1)
    count = len(normals)
    if count > _FLOAT_FRAMES:
        helper = (np.abs(normals[:, 0]) > 0.9).view(np.int8)  # 1 where a = y
        along = normals[np.arange(count), helper]  # n . a
        scale = mu / np.sqrt(1.0 - along * along)
        frames = np.empty((count, 3, 3))
        frames[:, 0] = normals
        np.matmul(normals[:, None, :], _CROSS[helper], out=frames[:, 1:2])
        np.subtract(normals * along[:, None], _HELPERS[helper], out=frames[:, 2])
        frames[:, 1:] *= scale[:, None, None]
        return frames
    rows = []
    for (x, y, z), friction in zip(normals.tolist(), mu.tolist(), strict=True):
        if abs(x) > 0.9:  # a = (0, 1, 0): n x a = (-z, 0, x)
            k = friction / math.sqrt(1.0 - y * y)
            rows.append((x, y, z, -z * k, 0.0, x * k, x * y * k, (y * y - 1.0) * k, z * y * k))
        else:  # a = (1, 0, 0): n x a = (0, z, -y)
            k = friction / math.sqrt(1.0 - x * x)
            rows.append((x, y, z, 0.0, z * k, -y * k, (x * x - 1.0) * k, y * x * k, z * x * k))
    return np.array(rows).reshape(-1, 3, 3)


@lru_cache(maxsize=MAX_EDGES)
def edge_circle(edges: int) -> np.ndarray:
    """Rows ``(1, cos(2 pi j / r), sin(2 pi j / r))`` for ``j = 0 .. r-1``, shape (r, 3),
    read-only: multiplied by :func:`scaled_frames` they give the pyramid's edges."""
    angles = 2.0 * np.pi * np.arange(edges) / edges
    circle = np.column_stack([np.ones(edges), np.cos(angles), np.sin(angles)])
    circle.setflags(write=False)
    return circle


def edge_directions(normals: np.ndarray, mu: np.ndarray, edges: int = 4) -> np.ndarray:
    """Pyramid edges ``n + mu b_j`` (not normalised), shape (n, edges, 3)."""
    normals = np.asarray(normals, dtype=float).reshape(-1, 3)
    mu = np.asarray(mu, dtype=float).reshape(-1)
    t1, t2 = tangent_basis(normals)
    angles = 2.0 * np.pi * np.arange(edges) / edges
    b = (
        np.cos(angles)[None, :, None] * t1[:, None, :]
        + np.sin(angles)[None, :, None] * t2[:, None, :]
    )
    return normals[:, None, :] + mu[:, None, None] * b


def face_normals(normals: np.ndarray, mu: np.ndarray, edges: int = 4) -> np.ndarray:
    """Inward unit normals ``a_j`` of the pyramid's faces, shape (n, edges, 3).

    A force ``f`` lies in contact ``i``'s pyramid exactly when ``a_ij . f >= 0`` for every ``j``
    (for ``mu > 0``). Face ``j`` lies between edges ``j`` and ``j + 1``; since the edges turn
    counter-clockwise about ``n``, ``e_j x e_(j+1)`` points into the pyramid. For ``mu = 0`` the
    pyramid is the ray along ``n`` and the faces are undefined (rows of NaN).
    """
    directions = edge_directions(normals, mu, edges)
    faces = cross(directions, np.roll(directions, -1, axis=1))
    with np.errstate(invalid="ignore", divide="ignore"):
        faces /= np.linalg.norm(faces, axis=2, keepdims=True)
    return faces
